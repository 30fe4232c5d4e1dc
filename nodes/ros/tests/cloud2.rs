//! PointCloud2 ⇄ points, and a property test that malformed clouds are errors, never panics.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use lfd_msgs::sensor_msgs::{PointCloud2, PointField};
use lfd_msgs::std_msgs::Header;
use lfd_ros::cloud2::{decode, encode, EncodeOptions};
use proptest::prelude::*;

fn pts() -> Vec<[f64; 3]> {
    (0..37)
        .map(|i| [i as f64 * 0.25, -(i as f64) * 0.5, 0.77 + i as f64 * 1e-3])
        .collect()
}

#[test]
fn xyz_and_xyzrgb_round_trip_in_both_endians() {
    let p = pts();
    let c: Vec<[u8; 3]> = (0..37).map(|i| [i as u8, 255 - i as u8, 7]).collect();
    for big in [false, true] {
        let opts = EncodeOptions { big_endian: big };
        let m = encode(Header::default(), &p, None, opts).unwrap();
        assert_eq!((m.point_step, m.data.len()), (16, 16 * 37));
        let d = decode(&m).unwrap();
        assert_eq!(d.points.len(), 37);
        for (a, b) in d.points.iter().zip(&p) {
            for k in 0..3 {
                assert_eq!(a[k], b[k] as f32 as f64);
            }
        }
        assert!(d.rgb.is_none());
        let m = encode(Header::default(), &p, Some(&c), opts).unwrap();
        assert_eq!(m.point_step, 32);
        assert_eq!(m.fields[3].name, "rgb");
        assert_eq!(m.fields[3].offset, 16);
        let d = decode(&m).unwrap();
        assert_eq!(d.rgb.as_deref(), Some(&c[..]));
    }
    // PCL's packing: r in bits 16–23 of the little-endian u32 at offset 16.
    let m = encode(
        Header::default(),
        &[[0.0; 3]],
        Some(&[[1, 2, 3]]),
        EncodeOptions::default(),
    )
    .unwrap();
    assert_eq!(&m.data[16..20], &[3, 2, 1, 0]);
}

#[test]
fn organized_non_dense_cloud_skips_nan_points() {
    let mut m = encode(
        Header::default(),
        &pts()[..6],
        None,
        EncodeOptions::default(),
    )
    .unwrap();
    m.height = 2;
    m.width = 3;
    m.row_step = 48;
    m.is_dense = false;
    m.data[16..20].copy_from_slice(&f32::NAN.to_le_bytes());
    let d = decode(&m).unwrap();
    assert_eq!((d.points.len(), d.skipped), (5, 1));
}

fn field(name: &str, offset: u32, datatype: u8) -> PointField {
    PointField {
        name: name.into(),
        offset,
        datatype,
        count: 1,
    }
}

/// A cloud of width 0 and 4·10⁹ rows has no points, and its layout has no rows to walk (found
/// by fuzzing: decoding walked every empty row, a hang of over 10 s on a 200-byte message).
#[test]
fn a_cloud_of_no_points_has_no_rows_to_walk() {
    let m = PointCloud2 {
        height: u32::MAX,
        width: 0,
        fields: vec![
            field("x", 0, PointField::FLOAT32),
            field("y", 4, PointField::FLOAT32),
            field("z", 8, PointField::FLOAT32),
        ],
        point_step: 16,
        row_step: 0,
        ..PointCloud2::default()
    };
    let layout = lfd_ros::cloud2::Layout::of(&m).unwrap();
    let text = format!("{layout:?}");
    assert!(text.contains("width: 0, height: 0,"), "{text}");
    assert_eq!(decode(&m).unwrap().points.len(), 0);
}

#[test]
fn malformed_clouds_are_errors() {
    let good = encode(Header::default(), &pts(), None, EncodeOptions::default()).unwrap();
    let mut m = good.clone();
    m.fields.retain(|f| f.name != "y");
    assert!(decode(&m)
        .unwrap_err()
        .to_string()
        .contains("field 'y' is missing"));
    let mut m = good.clone();
    m.point_step = 8;
    m.row_step = 8 * 37;
    m.data.truncate(8 * 37);
    assert!(decode(&m)
        .unwrap_err()
        .to_string()
        .contains("does not fit in point_step 8"));
    let mut m = good.clone();
    m.data.pop();
    assert!(decode(&m)
        .unwrap_err()
        .to_string()
        .contains("data has 591 bytes but row_step 592 · height 1 = 592"));
    let mut m = good.clone();
    m.fields[0] = field("x", 0, PointField::INT32);
    assert!(decode(&m)
        .unwrap_err()
        .to_string()
        .contains("must be FLOAT32 or FLOAT64"));
    let mut m = good.clone();
    m.fields[2] = field("z", 8, 42);
    assert!(decode(&m)
        .unwrap_err()
        .to_string()
        .contains("unknown datatype 42"));
    let mut m = good;
    m.width = u32::MAX;
    m.height = u32::MAX;
    assert!(decode(&m).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 3000, .. ProptestConfig::default() })]
    #[test]
    fn random_layouts_never_panic(
        width in 0u32..40, height in 0u32..4, point_step in 0u32..40, row_extra in 0u32..9,
        offsets in proptest::collection::vec((0u32..48, 0u8..10, 0u32..3), 0..5),
        names in proptest::collection::vec(prop_oneof![Just("x"), Just("y"), Just("z"), Just("rgb"), Just("q")], 0..5),
        big in any::<bool>(), data_len_delta in -3i64..3, seed in any::<u64>(),
    ) {
        let fields: Vec<PointField> = offsets.iter().zip(names.iter().cycle())
            .map(|((o, t, c), n)| PointField { name: n.to_string(), offset: *o, datatype: *t, count: *c })
            .collect();
        let row_step = width.saturating_mul(point_step).saturating_add(row_extra);
        let len = (row_step as i64 * height as i64 + data_len_delta).max(0) as usize;
        let mut s = seed;
        let data: Vec<u8> = (0..len).map(|_| { s = s.wrapping_mul(6364136223846793005).wrapping_add(1); (s >> 56) as u8 }).collect();
        let m = PointCloud2 { header: Header::default(), height, width, fields, is_bigendian: big, point_step, row_step, data, is_dense: false };
        let _ = decode(&m);
    }

    #[test]
    fn random_bytes_of_a_valid_layout_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..700)) {
        let mut m = encode(Header::default(), &[[0.0; 3]; 20], Some(&[[0u8; 3]; 20]), EncodeOptions::default()).unwrap();
        m.data = bytes;
        let r = decode(&m);
        prop_assert_eq!(r.is_ok(), m.data.len() == 640);
    }
}
