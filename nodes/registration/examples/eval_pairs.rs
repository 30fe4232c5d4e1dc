//! Scratch evaluation on ../shared/bench (not part of tests).
use lfd_registration::*;
use std::time::Instant;

fn read_xyz(path: &str) -> Vec<[f64; 3]> {
    let s = std::fs::read_to_string(path).unwrap();
    let mut data = false;
    let mut out = vec![];
    for l in s.lines() {
        if l.starts_with("DATA") {
            data = true;
            continue;
        }
        if !data && path.ends_with(".pcd") {
            continue;
        }
        let v: Vec<f64> = l.split_whitespace().map(|t| t.parse().unwrap()).collect();
        if v.len() == 3 {
            out.push([v[0], v[1], v[2]]);
        }
    }
    out
}

fn vox(p: Vec<[f64; 3]>) -> Vec<[f64; 3]> {
    match std::env::var("VOX") { Ok(v) => lfd_cloud::voxel_downsample(&p, v.parse().unwrap()).unwrap(), Err(_) => p }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let mode = args.get(1).map(|s| s.as_str()).unwrap_or("pairs");
    let dir = "/work/shared/bench/pairs";
    let mut p = RpmParams::transfer();
    if let Some(k) = args.get(2) {
        if k == "gauss" {
            p.kernel = CorrKernel::Gaussian;
        }
    }
    if let Some(e) = args.get(3) {
        p.exact_final_fit = e == "exact";
    }
    if mode == "rank" {
        let ldir = "/work/shared/bench/library148";
        let demos: Vec<Vec<[f64; 3]>> = (0..148)
            .map(|i| {
                lfd_cloud::read_pcd(format!("{ldir}/demos/demo{i:03}.pcd"))
                    .unwrap()
                    .points
            })
            .collect();
        let scene = lfd_cloud::read_pcd(format!("{ldir}/scene.pcd"))
            .unwrap()
            .points;
        let demos: Vec<_> = demos.into_iter().map(vox).collect();
        let scene = vox(scene);
        println!("scene {} points, demo0 {}", scene.len(), demos[0].len());
        let mut rp = RpmParams::cost();
        if let Some(k) = args.get(2) {
            if k == "gauss" {
                rp.kernel = CorrKernel::Gaussian;
            }
        }
        if let Some(e) = args.get(3) {
            rp.exact_final_fit = e == "exact";
        }
        if let Some(v) = args.get(4) {
            rp.reg_final = v.parse().unwrap();
        }
        if let Some(v) = args.get(5) {
            rp.reg_init = v.parse().unwrap();
        }
        let t = Instant::now();
        let ranker = DemoRanker::new(&demos, rp).unwrap();
        println!("prepare {:?}", t.elapsed());
        let t = Instant::now();
        let r = ranker.rank(&scene).unwrap();
        println!("rank {:?}", t.elapsed());
        let pos = r.iter().position(|e| e.index == 17).unwrap();
        println!("true demo017 at position {pos}");
        for e in r.iter().take(5) {
            println!("{} {:?}", e.index, e.cost);
        }
        println!("{:?}", r[pos]);
    }
    if mode == "neardup" || mode == "indep" {
        let mut rp = RpmParams::cost();
        rp.kernel = CorrKernel::Gaussian;
        rp.exact_final_fit = false;
        rp.voxel = std::env::var("VOXP").map(|v| v.parse().unwrap()).unwrap_or(rp.voxel);
        if let Some(v) = args.get(2) {
            rp.reg_final = v.parse().unwrap();
        }
        if let Some(v) = args.get(3) {
            rp.reg_init = v.parse().unwrap();
        }
        if let Some(v) = args.get(4) {
            rp.rad_final = v.parse().unwrap();
        }
        let mut worst = 0usize;
        let mut ratios = vec![];
        for seed in 0..std::env::var("SEEDS").map(|v| v.parse().unwrap()).unwrap_or(6u64) {
            let lib = if mode == "neardup" {
                lfd_cloud::synth::make_near_duplicate_library(
                    seed,
                    20,
                    200,
                    (seed as usize * 5 + 2) % 20,
                    &Default::default(),
                )
            } else {
                lfd_cloud::synth::make_library(seed + 100, 20, 200, (seed as usize * 5 + 2) % 20)
            };
            let demos: Vec<Vec<[f64; 3]>> = lib.demos.iter().map(|d| d.points.clone()).collect();
            let demos: Vec<_> = demos.into_iter().map(vox).collect();
            let ranker = DemoRanker::new(&demos, rp).unwrap();
            let r = ranker.rank(&vox(lib.scene.points.clone())).unwrap();
            let pos = r.iter().position(|e| e.index == lib.true_index).unwrap();
            worst = worst.max(pos);
            let other = r.iter().find(|e| e.index != lib.true_index).unwrap();
            ratios.push(other.cost.total / r[pos].cost.total);
            if std::env::var("V").is_ok() {
                for e in r.iter().take(4) {
                    println!(
                        "  {} tot {:.3e} fr {:.3e} ir {:.3e} fb {:.3e} gb {:.3e} su {:.3} tu {:.3}",
                        e.index,
                        e.cost.total,
                        e.cost.forward_residual,
                        e.cost.inverse_residual,
                        e.cost.forward_bending,
                        e.cost.inverse_bending,
                        e.cost.source_unmatched,
                        e.cost.target_unmatched
                    );
                }
                let e = &r[pos];
                println!("  TRUE {} tot {:.3e} fr {:.3e} ir {:.3e} fb {:.3e} gb {:.3e} su {:.3} tu {:.3}", e.index, e.cost.total, e.cost.forward_residual, e.cost.inverse_residual, e.cost.forward_bending, e.cost.inverse_bending, e.cost.source_unmatched, e.cost.target_unmatched);
            }
            println!(
                "seed {seed}: true at {pos}, best-other/true {:.3}",
                other.cost.total / r[pos].cost.total
            );
        }
        println!("worst position {worst}");
    }
    if mode == "gen" {
        let mut p = RpmParams::transfer();
        for kv in args[2..].iter() {
            let (k, v) = kv.split_once('=').unwrap();
            match k {
                "rad_init" => p.rad_init = v.parse().unwrap(),
                "rad_final" => p.rad_final = v.parse().unwrap(),
                "n_iter" => p.n_iter = v.parse().unwrap(),
                "reg_init" => p.reg_init = v.parse().unwrap(),
                "reg_final" => p.reg_final = v.parse().unwrap(),
                "sink" => p.sinkhorn_iters = v.parse().unwrap(),
                "frac" => p.outlier_frac = v.parse().unwrap(),
                "prior" => p.outlier_prior = v.parse().unwrap(),
                "lap" => p.kernel = CorrKernel::Laplacian,
                "exact" => p.exact_final_fit = true,
                _ => panic!(),
            }
        }
        let mut errs = vec![];
        for seed in 0..16u64 {
            let pair = lfd_cloud::synth::make_pair(500 + seed, 200);
            let r = register(&pair.src.points, &pair.tgt.points, &p).unwrap();
            let e: f64 = pair
                .src
                .points
                .iter()
                .zip(&pair.gt_src_warped)
                .map(|(s, g)| {
                    let q = r.forward.apply(s);
                    ((q[0] - g[0]).powi(2) + (q[1] - g[1]).powi(2) + (q[2] - g[2]).powi(2)).sqrt()
                })
                .sum::<f64>()
                / 200.0;
            errs.push(e * 1000.0);
        }
        let mut sorted = errs.clone();
        sorted.sort_by(f64::total_cmp);
        println!(
            "median {:.2} mean {:.2}  {:?}",
            (sorted[7] + sorted[8]) / 2.0,
            errs.iter().sum::<f64>() / 16.0,
            errs.iter()
                .map(|e| (e * 10.0).round() / 10.0)
                .collect::<Vec<_>>()
        );
    }
    if mode == "one" {
        let src = read_xyz(&format!("{dir}/h200000_N200_src.pcd"));
        let tgt = read_xyz(&format!("{dir}/h200000_N200_tgt.pcd"));
        let r = register(&src, &tgt, &p).unwrap();
        println!("{}", r.cost.total);
    }
    if mode == "corr" {
        let base = "h200000_N200";
        let src = read_xyz(&format!("{dir}/{base}_src.pcd"));
        let tgt = read_xyz(&format!("{dir}/{base}_tgt.pcd"));
        let cp = lfd_registration::correspondence::CorrParams {
            radius: 0.02,
            kernel: p.kernel,
            outlier_prior: 0.1,
            outlier_frac: 0.2,
            sinkhorn_iters: args.get(3).map(|s| s.parse().unwrap()).unwrap_or(10),
        };
        let t = Instant::now();
        let mut acc = 0.0;
        for _ in 0..2000 {
            let c =
                lfd_registration::correspondence::soft_correspondence(&src, &src, &tgt, &tgt, &cp);
            acc += c.wt_n[0];
        }
        println!("corr {:?} per call ({acc})", t.elapsed() / 2000);
    }
    if mode == "time" {
        for base in ["h200000_N200", "h400000_N400"] {
            let src = read_xyz(&format!("{dir}/{base}_src.pcd"));
            let tgt = read_xyz(&format!("{dir}/{base}_tgt.pcd"));
            for _ in 0..3 {
                let t = Instant::now();
                let a = PreparedCloud::new("s", &src, p.scaling).unwrap();
                let b = PreparedCloud::new("t", &tgt, p.scaling).unwrap();
                let t1 = t.elapsed();
                let t = Instant::now();
                let _r = register_prepared(&a, &b, &p).unwrap();
                println!("{base} prepare {:?} register {:?}", t1, t.elapsed());
            }
        }
    }
    if mode == "pairs" {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .filter(|n| n.ends_with("_src.pcd"))
            .collect();
        names.sort();
        for n in names {
            let base = n.trim_end_matches("_src.pcd");
            let src = read_xyz(&format!("{dir}/{base}_src.pcd"));
            let tgt = read_xyz(&format!("{dir}/{base}_tgt.pcd"));
            let gt = read_xyz(&format!("{dir}/{base}_gt.txt"));
            let t = Instant::now();
            let r = register(&src, &tgt, &p).unwrap();
            let el = t.elapsed();
            let err: f64 = src
                .iter()
                .zip(&gt)
                .map(|(s, g)| {
                    let q = r.forward.apply(s);
                    ((q[0] - g[0]).powi(2) + (q[1] - g[1]).powi(2) + (q[2] - g[2]).powi(2)).sqrt()
                })
                .sum::<f64>()
                / src.len() as f64;
            println!(
                "{base}: err {:.2} mm  time {:.2} ms",
                err * 1000.0,
                el.as_secs_f64() * 1000.0
            );
        }
    }
}

