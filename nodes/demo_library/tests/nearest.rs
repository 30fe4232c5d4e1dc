//! Nearest segment by registration cost (paper §4): the 148-demo bench library, the
//! descriptor prefilter, and a 10 000-segment library.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use common::{library148, temp_dir};
use lfd_cloud::synth::{make_library, make_near_duplicate_library, NearDuplicateOptions};
use lfd_demo_library::nearest::{chamfer, descriptor};
use lfd_demo_library::synth::multi_segment_recording;
use lfd_demo_library::{Library, NearestIndex, Recording};
use lfd_registration::RpmParams;

fn many(demo: &str, clouds: &[Vec<[f64; 3]>], samples: usize) -> Recording {
    multi_segment_recording(demo, "overhand_knot", clouds, samples)
}

#[test]
fn bench_library_148_finds_the_true_demo_with_and_without_prefilter() {
    let (clouds, scene, want) = library148();
    let tmp = temp_dir("nearest148");
    let mut lib = Library::open(tmp.join("d.db")).unwrap();
    lib.commit(&many("demo-000001", &clouds, 5)).unwrap();
    let mut index = NearestIndex::new(RpmParams::cost());
    let (all, stats) = index.find(&lib, &scene, 0, None, 0).unwrap();
    assert_eq!(stats.registered, 148);
    assert_eq!(stats.prepared, 148);
    assert_eq!(all[0].key.index, want, "true demo first without prefilter");
    assert!(all.windows(2).all(|w| w[0].cost.total <= w[1].cost.total));
    // Cached: the second lookup prepares nothing.
    let (_, stats) = index.find(&lib, &scene, 5, None, 0).unwrap();
    assert_eq!(stats.prepared, 0);
    // The descriptor's own rank of the true demo (the prefilter must keep it).
    let d_scene = descriptor(&scene);
    let mut by_desc: Vec<(f64, usize)> = clouds
        .iter()
        .enumerate()
        .map(|(i, c)| (chamfer(&d_scene, &descriptor(c)), i))
        .collect();
    by_desc.sort_by(|a, b| a.0.total_cmp(&b.0));
    let desc_rank = by_desc.iter().position(|x| x.1 == want as usize).unwrap();
    println!("descriptor rank of the true demo: {desc_rank} of 148");
    assert!(desc_rank < 100, "{desc_rank}");
    // The default prefilter (100) keeps the answer.
    let k = 100;
    let (top, stats) = index.find(&lib, &scene, 3, None, k).unwrap();
    assert_eq!(stats.registered, k);
    assert_eq!(top[0].key.index, want, "prefilter {k}");
    assert_eq!(top[0].cost, all[0].cost, "same cost with prefilter {k}");
    // Task filter and errors.
    let e = index
        .find(&lib, &scene, 3, Some("laundry"), 0)
        .unwrap_err()
        .to_string();
    assert_eq!(e, "the library has no segments of task 'laundry'");
    let e = index
        .find(&lib, &[[f64::NAN; 3]], 3, None, 0)
        .unwrap_err()
        .to_string();
    assert_eq!(e, "the scene cloud has no finite points");
}

#[test]
fn prefilter_keeps_the_answer_on_near_duplicate_and_independent_libraries() {
    let tmp = temp_dir("nearest_dup");
    for seed in 0..3u64 {
        for near in [true, false] {
            let truth = (seed as usize * 7 + 3) % 30;
            let (clouds, scene) = if near {
                let l = make_near_duplicate_library(
                    seed,
                    30,
                    200,
                    truth,
                    &NearDuplicateOptions::default(),
                );
                (
                    l.demos.iter().map(|d| d.points.clone()).collect::<Vec<_>>(),
                    l.scene.points,
                )
            } else {
                let l = make_library(500 + seed, 30, 200, truth);
                (
                    l.demos.iter().map(|d| d.points.clone()).collect::<Vec<_>>(),
                    l.scene.points,
                )
            };
            let path = tmp.join(format!("d{seed}{near}.db"));
            let mut lib = Library::open(&path).unwrap();
            lib.commit(&many("demo-000001", &clouds, 3)).unwrap();
            let mut index = NearestIndex::new(RpmParams::cost());
            let (full, _) = index.find(&lib, &scene, 1, None, 0).unwrap();
            let (pre, _) = index.find(&lib, &scene, 1, None, 10).unwrap();
            assert_eq!(
                full[0].key.index as usize, truth,
                "seed {seed} near {near}: full scan"
            );
            assert_eq!(
                pre[0].key, full[0].key,
                "seed {seed} near {near}: prefilter 10 of 30"
            );
        }
    }
}

#[test]
fn ten_thousand_segments() {
    let n = 10_000;
    let truth = 6_173;
    let lib_data = make_library(77, n, 120, truth);
    let clouds: Vec<Vec<[f64; 3]>> = lib_data.demos.iter().map(|d| d.points.clone()).collect();
    let tmp = temp_dir("nearest10k");
    let path = tmp.join("d.db");
    let mut lib = Library::open(&path).unwrap();
    lib.commit(&many("demo-000001", &clouds, 2)).unwrap();
    assert_eq!(lib.list(None).unwrap().len(), n);
    let mut index = NearestIndex::new(RpmParams::cost());
    let (top, stats) = index
        .find(&lib, &lib_data.scene.points, 5, None, 100)
        .unwrap();
    assert_eq!(stats.candidates, n);
    assert_eq!(stats.registered, 100);
    assert_eq!(top[0].key.index, truth as u32);
    // Deleting invalidates the cache: the segments are gone from the answers.
    lib.delete("demo-000001").unwrap();
    index.invalidate();
    let e = index
        .find(&lib, &lib_data.scene.points, 5, None, 100)
        .unwrap_err()
        .to_string();
    assert_eq!(e, "the library has no segments");
    assert_eq!(index.cached(), 0);
}
