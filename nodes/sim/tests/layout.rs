//! The seeded start layouts: each kind is what it says (its total turn, its waves), every
//! layout is the rope's length, flat on the table, inside the reachable region and clear of
//! itself, and a seed always gives the same layout.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_sim::layout::{layout, Layout, LayoutKind};
use lfd_sim::rope::RopeParams;
use lfd_sim::scenario::Workspace;
use lfd_sim::world::TableParams;

fn draw(seed: u64) -> Layout {
    layout(
        seed,
        &RopeParams::default(),
        &TableParams::default(),
        &Workspace::reach(),
    )
    .unwrap()
}

fn distance_2d(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// The largest |heading − first heading| along the rope (rad).
fn largest_swing(l: &Layout) -> f64 {
    let h: Vec<f64> = l
        .shape
        .windows(2)
        .map(|w| (w[1][1] - w[0][1]).atan2(w[1][0] - w[0][0]))
        .collect();
    h.iter()
        .map(|x| {
            let mut d = x - h[0];
            while d > std::f64::consts::PI {
                d -= 2.0 * std::f64::consts::PI;
            }
            while d < -std::f64::consts::PI {
                d += 2.0 * std::f64::consts::PI;
            }
            d.abs()
        })
        .fold(0.0, f64::max)
}

#[test]
fn every_layout_is_the_rope_on_the_table_inside_the_region_and_clear_of_itself() {
    let (rope, table, region) = (
        RopeParams::default(),
        TableParams::default(),
        Workspace::reach(),
    );
    for seed in 0..120 {
        let l = draw(seed);
        assert_eq!(l.seed, seed);
        assert_eq!(l.kind, LayoutKind::ALL[(seed % 6) as usize], "seed {seed}");
        assert_eq!(l.shape.len(), rope.segments + 1, "seed {seed}");
        for w in l.shape.windows(2) {
            let d = distance_2d(&w[0], &w[1]);
            assert!(
                (d - rope.segment_length()).abs() < 1e-9,
                "seed {seed}: chord {d}"
            );
        }
        for p in &l.shape {
            assert!(
                (p[2] - (table.top + rope.radius)).abs() < 1e-12,
                "seed {seed}"
            );
            assert!(
                (region.x[0]..=region.x[1]).contains(&p[0])
                    && (region.y[0]..=region.y[1]).contains(&p[1]),
                "seed {seed} ({}): {p:?} outside the region",
                l.kind
            );
        }
        // No two nodes further than two apart along the rope come within two radii.
        for i in 0..l.shape.len() {
            for j in (i + 3)..l.shape.len() {
                let d = distance_2d(&l.shape[i], &l.shape[j]);
                assert!(
                    d > 2.0 * rope.radius,
                    "seed {seed} ({}): nodes {i} and {j} {d:.4} m apart",
                    l.kind
                );
            }
        }
    }
}

#[test]
fn each_kind_has_its_shape() {
    for seed in 0..120 {
        let l = draw(seed);
        let (turn, swing) = (l.turn().abs(), largest_swing(&l));
        let ok = match l.kind {
            LayoutKind::Straight => turn < 1e-6 && swing < 1e-6,
            LayoutKind::Arc => (0.75..=2.05).contains(&turn),
            // One full wave: back to the start heading, having swung out by at least 0.5 rad.
            LayoutKind::S => turn < 0.1 && swing > 0.45,
            LayoutKind::U => (2.95..=3.45).contains(&turn),
            LayoutKind::Loop => (3.65..=4.05).contains(&turn),
            // Anything smooth; a random draw may be nearly straight.
            LayoutKind::Random => turn < 8.0,
        };
        assert!(
            ok,
            "seed {seed} ({}): turn {turn:.3}, swing {swing:.3}",
            l.kind
        );
    }
}

#[test]
fn a_straight_layout_lies_across_the_table() {
    for seed in (0..120).step_by(6) {
        let l = draw(seed);
        assert_eq!(l.kind, LayoutKind::Straight);
        let (a, b) = (l.shape[0], l.shape[l.shape.len() - 1]);
        let across = (b[0] - a[0]).abs().atan2((b[1] - a[1]).abs());
        assert!(across <= 0.35 + 1e-9, "seed {seed}: {across:.3} rad off ±y");
    }
}

#[test]
fn a_seed_gives_the_same_layout_and_seeds_differ() {
    assert_eq!(draw(17), draw(17));
    assert_ne!(draw(17).shape, draw(23).shape);
    assert_eq!(draw(17).kind, draw(23).kind);
}

#[test]
fn a_region_too_small_is_named() {
    let tiny = Workspace {
        x: [0.5, 0.6],
        y: [0.0, 0.1],
    };
    let e = layout(0, &RopeParams::default(), &TableParams::default(), &tiny)
        .unwrap_err()
        .to_string();
    assert!(e.contains("layout.region"), "{e}");
    assert!(e.contains("no straight layout"), "{e}");
}
