//! PCD reading and writing: round trips, PCL-style files, invalid points, malformed input.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::fs;
use std::path::{Path, PathBuf};

use lfd_cloud::pcd::{read_pcd, read_pcd_from, write_pcd, write_pcd_to, PcdEncoding, ReadOptions};
use lfd_cloud::rng::Rng;
use lfd_cloud::{CloudError, Location, PointCloud};

fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lfd_cloud_pcd_{name}_{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn f32_rounded(p: &[f64; 3]) -> [f64; 3] {
    p.map(|v| f64::from(v as f32))
}

fn sample_cloud(seed: u64, n: usize, with_rgb: bool) -> PointCloud {
    let mut rng = Rng::seed_from_u64(seed);
    let mut points: Vec<[f64; 3]> = (0..n)
        .map(|_| {
            [
                rng.uniform_range(-2.0, 2.0),
                rng.uniform_range(-2.0, 2.0),
                rng.uniform_range(0.0, 2.0),
            ]
        })
        .collect();
    // Values whose text form needs care.
    points.extend([
        [0.0, -0.0, 1.0],
        [1e-7, -3.5e-9, 1e20],
        [123_456.79, -0.1, 0.3],
        [f64::from(f32::MIN_POSITIVE), f64::from(f32::MAX), -1e-30],
    ]);
    if with_rgb {
        let rgb = (0..points.len())
            .map(|i| {
                let v = rng.next_u64().to_le_bytes();
                if i == 0 {
                    [255, 255, 255]
                } else {
                    [v[0], v[1], v[2]]
                }
            })
            .collect();
        PointCloud::with_rgb(points, rgb).unwrap()
    } else {
        PointCloud::new(points)
    }
}

fn encode(cloud: &PointCloud, encoding: PcdEncoding) -> Vec<u8> {
    let mut bytes = Vec::new();
    write_pcd_to(&mut bytes, cloud, encoding).unwrap();
    bytes
}

fn read_err(bytes: &[u8]) -> String {
    match read_pcd_from(bytes) {
        Ok(c) => panic!("expected an error, read {} points", c.len()),
        Err(e) => e.to_string(),
    }
}

fn assert_contains(msg: &str, words: &[&str]) {
    for w in words {
        assert!(msg.contains(w), "message {msg:?} lacks {w:?}");
    }
}

const XYZ_HEADER: &str = "# .PCD v0.7 - Point Cloud Data file format
VERSION 0.7
FIELDS x y z
SIZE 4 4 4
TYPE F F F
COUNT 1 1 1
WIDTH 2
HEIGHT 1
VIEWPOINT 0 0 0 1 0 0 0
POINTS 2
";

#[test]
fn round_trips_in_every_encoding_with_and_without_rgb() {
    for encoding in [PcdEncoding::Ascii, PcdEncoding::Binary] {
        for with_rgb in [false, true] {
            let cloud = sample_cloud(11, 300, with_rgb);
            let back = read_pcd_from(encode(&cloud, encoding).as_slice()).unwrap();
            assert_eq!(back.len(), cloud.len(), "{encoding:?} rgb={with_rgb}");
            for (a, b) in cloud.points.iter().zip(&back.points) {
                let expected = f32_rounded(a);
                // Bit-exact, so -0.0 stays -0.0.
                assert_eq!(
                    expected.map(f64::to_bits),
                    b.map(f64::to_bits),
                    "{encoding:?}"
                );
            }
            assert_eq!(back.rgb, cloud.rgb, "{encoding:?}");
        }
    }
}

#[test]
fn header_is_written_like_pcl() {
    let cloud = PointCloud::with_rgb(vec![[1.0, 2.0, 3.0]], vec![[1, 2, 3]]).unwrap();
    let ascii = String::from_utf8(encode(&cloud, PcdEncoding::Ascii)).unwrap();
    assert_eq!(
        ascii,
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\n\
         SIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 1\nHEIGHT 1\n\
         VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\nDATA ascii\n1 2 3 66051\n"
    );
    let binary = encode(&cloud, PcdEncoding::Binary);
    let text = String::from_utf8_lossy(&binary);
    assert!(text.contains("TYPE F F F F\n"));
    let data = &binary[binary.len() - 16..];
    assert_eq!(&data[..4], &1.0f32.to_le_bytes());
    // rgb as a float whose bits are 0x00RRGGBB, little endian.
    assert_eq!(&data[12..], &0x0001_0203u32.to_le_bytes());

    let plain = String::from_utf8(encode(&PointCloud::new(vec![]), PcdEncoding::Ascii)).unwrap();
    assert!(plain.contains("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 0\n"));
    assert!(plain.ends_with("POINTS 0\nDATA ascii\n"));
    assert!(read_pcd_from(plain.as_bytes()).unwrap().is_empty());
}

#[test]
fn files_are_written_atomically_and_read_back() {
    let dir = scratch_dir("files");
    let path = dir.join("cloud.pcd");
    let cloud = sample_cloud(3, 50, true);
    for encoding in [PcdEncoding::Binary, PcdEncoding::Ascii] {
        write_pcd(&path, &cloud, encoding).unwrap();
        let back = read_pcd(&path).unwrap();
        assert_eq!(back.len(), cloud.len());
        assert_eq!(back.rgb, cloud.rgb);
    }
    // Only the target is left in the directory: no temporary files.
    let names: Vec<_> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("cloud.pcd")]);

    // A cloud breaking its invariant is refused and the old file is untouched.
    let before = fs::read(&path).unwrap();
    let bad = PointCloud {
        points: vec![[0.0; 3]; 2],
        rgb: Some(vec![[0; 3]]),
    };
    let err = write_pcd(&path, &bad, PcdEncoding::Binary).unwrap_err();
    assert!(matches!(
        err,
        CloudError::Mismatch {
            expected: 2,
            found: 1,
            ..
        }
    ));
    assert_eq!(fs::read(&path).unwrap(), before);

    // Writing into a missing directory names the path.
    let missing = dir.join("nope").join("c.pcd");
    let msg = write_pcd(&missing, &cloud, PcdEncoding::Ascii)
        .unwrap_err()
        .to_string();
    assert_contains(&msg, &["nope/c.pcd"]);
    fs::remove_dir_all(&dir).unwrap();
}

/// Appends one little-endian value of each listed field to `out`.
fn push_record(out: &mut Vec<u8>, values: &[(&str, f64)]) {
    for &(kind, v) in values {
        match kind {
            "F4" => out.extend_from_slice(&(v as f32).to_le_bytes()),
            "F8" => out.extend_from_slice(&v.to_le_bytes()),
            "U1" => out.push(v as u8),
            "U2" => out.extend_from_slice(&(v as u16).to_le_bytes()),
            "U4" => out.extend_from_slice(&(v as u32).to_le_bytes()),
            "I2" => out.extend_from_slice(&(v as i16).to_le_bytes()),
            "I8" => out.extend_from_slice(&(v as i64).to_le_bytes()),
            other => panic!("unknown kind {other}"),
        }
    }
}

#[test]
fn reads_pcl_style_binary_with_extra_fields_padding_and_counts() {
    // Fields in an unusual order, mixed types, `_` padding with COUNT 3, a 4-element
    // histogram, an rgb stored as a float, y as a double.
    let header = "# .PCD v0.7 - Point Cloud Data file format
VERSION 0.7
FIELDS normal_x x _ y z rgb hist intensity label
SIZE 4 4 1 8 4 4 4 2 8
TYPE F F U F F F F U I
COUNT 1 1 3 1 1 1 4 1 1
WIDTH 2
HEIGHT 1
VIEWPOINT 0 0 0 1 0 0 0
POINTS 2
DATA binary
";
    let mut bytes = header.as_bytes().to_vec();
    for (i, (x, y, z)) in [(0.5, -0.25, 0.78), (0.1, 0.2, 0.3)]
        .into_iter()
        .enumerate()
    {
        let mut rec = Vec::new();
        push_record(&mut rec, &[("F4", 0.7), ("F4", x)]);
        rec.extend_from_slice(&[0xee; 3]);
        push_record(&mut rec, &[("F8", y), ("F4", z)]);
        rec.extend_from_slice(&(0x00ab_cdef - i as u32).to_le_bytes());
        push_record(
            &mut rec,
            &[
                ("F4", 1.0),
                ("F4", 2.0),
                ("F4", 3.0),
                ("F4", 4.0),
                ("U2", 900.0),
                ("I8", -5.0),
            ],
        );
        assert_eq!(rec.len(), 4 + 4 + 3 + 8 + 4 + 4 + 16 + 2 + 8);
        bytes.extend_from_slice(&rec);
    }
    // Trailing bytes after the last point are ignored, as PCL does.
    bytes.extend_from_slice(b"\n");
    let cloud = read_pcd_from(bytes.as_slice()).unwrap();
    assert_eq!(
        cloud.points,
        vec![
            [f64::from(0.5f32), -0.25, f64::from(0.78f32)],
            [f64::from(0.1f32), 0.2, f64::from(0.3f32)]
        ]
    );
    assert_eq!(
        cloud.rgb,
        Some(vec![[0xab, 0xcd, 0xef], [0xab, 0xcd, 0xee]])
    );
}

#[test]
fn reads_pcl_style_ascii_with_extra_fields_padding_and_counts() {
    let red_as_float = format!("{:e}", f32::from_bits(0x00ff_0000));
    let text = format!(
        "# comment line\n\
         VERSION .7\r\n\
         FIELDS x y z _ rgb normal_x normal_y normal_z curvature fpfh\n\
         SIZE 4 4 4 1 4 4 4 4 4 4\n\
         TYPE F F F U F F F F F F\n\
         COUNT 1 1 1 4 1 1 1 1 1 3\n\
         WIDTH 3\n\
         HEIGHT 1\n\
         VIEWPOINT 0 0 0 1 0 0 0\n\
         POINTS 3\n\
         DATA ascii\n\
         0.1 0.2 0.3 0 0 0 0 65280 0 0 1 0.01 1 2 3\n\
         \n\
         -1.5 2.5e-3 .75 9 9 9 9 {red_as_float} nan nan nan nan 0 0 0\r\n\
         1 2 3 0 0 0 0 255 0 0 1 0 4 5 6"
    );
    let cloud = read_pcd_from(text.as_bytes()).unwrap();
    let f = |v: f32| f64::from(v);
    assert_eq!(
        cloud.points,
        vec![
            [f(0.1), f(0.2), f(0.3)],
            [f(-1.5), f(2.5e-3), f(0.75)],
            [1.0, 2.0, 3.0]
        ]
    );
    // An integer token is the bits (PCL's way); a float token is the float (older writers).
    assert_eq!(cloud.rgb, Some(vec![[0, 255, 0], [255, 0, 0], [0, 0, 255]]));
}

#[test]
fn reads_double_and_integer_coordinates_rgba_and_organized_clouds() {
    let text = "VERSION 0.7
FIELDS rgba z y x
SIZE 4 8 2 1
TYPE U F I U
COUNT 1 1 1 1
WIDTH 2
HEIGHT 2
POINTS 4
DATA ascii
4278387201 0.123456789012 -3 7
0 1 2 3
16777215 -1 -32768 255
1 0 0 0
";
    let cloud = read_pcd_from(text.as_bytes()).unwrap();
    assert_eq!(
        cloud.points,
        vec![
            [7.0, -3.0, 0.123_456_789_012],
            [3.0, 2.0, 1.0],
            [255.0, -32768.0, -1.0],
            [0.0, 0.0, 0.0]
        ]
    );
    // rgba 0xFF030201: alpha dropped.
    assert_eq!(
        cloud.rgb,
        Some(vec![
            [0x03, 0x02, 0x01],
            [0, 0, 0],
            [255, 255, 255],
            [0, 0, 1]
        ])
    );
}

#[test]
fn invalid_points_are_dropped_unless_kept() {
    let cloud = PointCloud::with_rgb(
        vec![
            [0.0, 0.0, 0.0],
            [f64::NAN, 0.0, 0.0],
            [1.0, 1.0, 1.0],
            [1.0, f64::INFINITY, 1.0],
            [2.0, 2.0, f64::NAN],
            [3.0, 3.0, 3.0],
        ],
        vec![
            [0, 0, 0],
            [1, 1, 1],
            [2, 2, 2],
            [3, 3, 3],
            [4, 4, 4],
            [5, 5, 5],
        ],
    )
    .unwrap();
    for encoding in [PcdEncoding::Binary, PcdEncoding::Ascii] {
        let bytes = encode(&cloud, encoding);
        let dense = read_pcd_from(bytes.as_slice()).unwrap();
        assert_eq!(
            dense.points,
            vec![[0.0; 3], [1.0; 3], [3.0; 3]],
            "{encoding:?}"
        );
        assert_eq!(dense.rgb, Some(vec![[0, 0, 0], [2, 2, 2], [5, 5, 5]]));
        let all = ReadOptions::new()
            .keep_invalid(true)
            .read_from(bytes.as_slice())
            .unwrap();
        assert_eq!(all.len(), 6);
        assert!(all.points[1][0].is_nan());
        assert_eq!(all.points[3][1], f64::INFINITY);
        assert_eq!(all.rgb.as_ref().map(Vec::len), Some(6));
    }
    let ascii = String::from_utf8(encode(&cloud, PcdEncoding::Ascii)).unwrap();
    assert!(ascii.contains("\nnan 0 0 "), "{ascii}");
    assert!(ascii.contains(" inf "), "{ascii}");
}

#[test]
fn malformed_headers_give_errors_naming_the_problem() {
    let body = "DATA ascii\n1 2 3\n4 5 6\n";
    let replace = |from: &str, to: &str| {
        assert!(XYZ_HEADER.contains(from));
        format!("{}{body}", XYZ_HEADER.replace(from, to))
    };
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            replace("WIDTH 2\n", ""),
            vec!["line 10", "missing required header line WIDTH"],
        ),
        (
            replace("FIELDS x y z\n", ""),
            vec!["missing required header line FIELDS"],
        ),
        (
            replace("POINTS 2\n", ""),
            vec!["missing required header line POINTS"],
        ),
        (
            XYZ_HEADER.to_owned(),
            vec!["line 10", "missing DATA line", "ends inside the header"],
        ),
        (String::new(), vec!["line 1", "missing DATA line"]),
        (
            format!("{XYZ_HEADER}DATA foo\n"),
            vec!["line 11", "unknown DATA type 'foo'"],
        ),
        (
            format!("{XYZ_HEADER}DATA\n"),
            vec!["line 11", "DATA takes one value, found 0"],
        ),
        (
            format!("{XYZ_HEADER}DATA binary_compressed\n\x08\0\0\0"),
            vec!["line 11", "unsupported", "binary_compressed"],
        ),
        (
            replace("SIZE 4 4 4", "SIZE 4 2 4"),
            vec!["line 5", "field 'y'", "TYPE F does not come in SIZE 2"],
        ),
        (
            replace("TYPE F F F", "TYPE F Q F"),
            vec!["line 5", "field 'y'", "unknown TYPE 'Q'"],
        ),
        (
            replace("SIZE 4 4 4", "SIZE 4 4"),
            vec!["line 4", "SIZE has 2 values but FIELDS names 3 fields"],
        ),
        (
            replace("TYPE F F F", "TYPE F F F F"),
            vec!["line 5", "TYPE has 4 values but FIELDS names 3 fields"],
        ),
        (
            replace("COUNT 1 1 1", "COUNT 1 1"),
            vec!["line 6", "COUNT has 2 values"],
        ),
        (
            replace("COUNT 1 1 1", "COUNT 1 0 1"),
            vec!["line 6", "field 'y' has COUNT 0"],
        ),
        (
            replace("COUNT 1 1 1", "COUNT 1 2 1"),
            vec!["field 'y' must have COUNT 1"],
        ),
        (
            replace("POINTS 2", "POINTS 5"),
            vec!["line 10", "POINTS 5 does not equal WIDTH 2 × HEIGHT 1"],
        ),
        (
            replace("HEIGHT 1", "HEIGHT 0"),
            vec!["POINTS 2 does not equal WIDTH 2 × HEIGHT 0"],
        ),
        (
            replace("WIDTH 2", "WIDTH two"),
            vec!["line 7", "WIDTH: cannot parse 'two'"],
        ),
        (
            replace("WIDTH 2", "WIDTH -2"),
            vec!["line 7", "WIDTH: cannot parse '-2'"],
        ),
        (
            replace("WIDTH 2", "WIDTH 2 3"),
            vec!["line 7", "WIDTH takes one value, found 2"],
        ),
        (
            replace("HEIGHT 1\n", "HEIGHT 1\nWIDTH 2\n"),
            vec!["line 9", "duplicate WIDTH line (first at line 7)"],
        ),
        (
            replace("VERSION 0.7", "version 0.7"),
            vec!["line 2", "unknown header keyword 'version'"],
        ),
        (
            replace("VIEWPOINT 0 0 0 1 0 0 0", "VIEWPOINT 0 0 0"),
            vec!["line 9", "VIEWPOINT needs 7 numbers"],
        ),
        (
            replace("FIELDS x y z", "FIELDS x y w"),
            vec!["line 3", "missing required field 'z' (FIELDS x y w)"],
        ),
        (
            replace("FIELDS x y z", "FIELDS x y y"),
            vec!["line 3", "field 'y' appears twice"],
        ),
        (
            replace("FIELDS x y z", "FIELDS"),
            vec!["line 3", "FIELDS names no fields"],
        ),
        (
            replace(
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1",
                "FIELDS x y z rgb\nSIZE 4 4 4 2\nTYPE F F F U\nCOUNT 1 1 1 1",
            ),
            vec!["line 4", "colour field 'rgb' must have SIZE 4 and COUNT 1"],
        ),
        (
            replace("COUNT 1 1 1", "COUNT 1 1 99999999999999999999"),
            vec!["line 6", "COUNT: cannot parse"],
        ),
        (
            replace(
                "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1",
                "FIELDS x y z big\nSIZE 4 4 4 8\nTYPE F F F F\nCOUNT 1 1 1 9223372036854775807",
            ),
            vec!["line 6", "overflows"],
        ),
    ];
    for (text, words) in cases {
        let msg = read_err(text.as_bytes());
        assert_contains(&msg, &words);
        assert!(msg.starts_with("PCD header"), "{msg}");
    }
    // Bytes that are not UTF-8 in the header.
    let mut bytes = XYZ_HEADER.as_bytes().to_vec();
    bytes.splice(0..0, *b"VERSION \xff\xfe\n");
    let msg = read_err(&bytes);
    assert_contains(&msg, &["line 1", "not valid UTF-8"]);
}

#[test]
fn malformed_ascii_data_gives_errors_naming_the_line() {
    let cases: Vec<(&str, Vec<&str>)> = vec![
        (
            "1 2 3\n4 abc 6\n",
            vec![
                "line 13",
                "field 'y'",
                "cannot parse 'abc' as TYPE F SIZE 4",
            ],
        ),
        (
            "1 2 3\n4 5\n",
            vec!["line 13", "expected 3 values", "found 2"],
        ),
        (
            "1 2 3\n4 5 6 7\n",
            vec!["line 13", "expected 3 values", "found 4"],
        ),
        (
            "1 2 3\n",
            vec!["the file ends after 1 of the header's POINTS 2 points"],
        ),
        ("", vec!["line 11", "ends after 0 of the header's POINTS 2"]),
        (
            "1 2 3\n4 5 6\n7 8 9\n",
            vec!["line 14", "more data lines than the header's POINTS 2"],
        ),
        (
            "1 2 3\n\n\n4,5,6\n",
            vec!["line 15", "expected 3 values, found 1"],
        ),
    ];
    for (data, words) in cases {
        let text = format!("{XYZ_HEADER}DATA ascii\n{data}");
        let msg = read_err(text.as_bytes());
        assert!(msg.starts_with("PCD data, line"), "{msg}");
        assert_contains(&msg, &words);
    }

    let header =
        "FIELDS x y z c\nSIZE 4 4 4 1\nTYPE F F F U\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA ascii\n";
    let msg = read_err(format!("{header}1 2 3 300\n").as_bytes());
    assert_contains(
        &msg,
        &["line 8", "field 'c'", "cannot parse '300' as TYPE U SIZE 1"],
    );
    let msg = read_err(format!("{header}1 2 3 -1\n").as_bytes());
    assert_contains(&msg, &["cannot parse '-1' as TYPE U SIZE 1"]);
    let mut bytes = format!("{header}1 2 ").into_bytes();
    bytes.extend_from_slice(b"\xff 0\n");
    let msg = read_err(&bytes);
    assert_contains(&msg, &["PCD data, line 8", "not valid UTF-8"]);
}

#[test]
fn truncated_binary_data_gives_an_error_naming_the_offset() {
    let cloud = PointCloud::new(vec![[1.0, 2.0, 3.0]; 4]);
    let bytes = encode(&cloud, PcdEncoding::Binary);
    let header_len = bytes.len() - 4 * 12;
    for cut in [1, 12, 13, 47] {
        let err = read_pcd_from(&bytes[..bytes.len() - cut]).unwrap_err();
        let complete = (48 - cut) / 12;
        match &err {
            CloudError::Data { location, .. } => {
                assert_eq!(*location, Location::Byte(header_len + complete * 12));
            }
            other => panic!("unexpected error {other:?}"),
        }
        assert_contains(
            &err.to_string(),
            &[
                "truncated binary data",
                &format!("point {} of 4 is incomplete", complete + 1),
                &format!("from byte offset {header_len}"),
                &format!("only {} bytes", 48 - cut),
            ],
        );
    }
}

#[test]
fn errors_from_files_name_the_path() {
    let dir = scratch_dir("paths");
    let path = dir.join("broken.pcd");
    fs::write(&path, format!("{XYZ_HEADER}DATA ascii\n1 2 3\n4 x 6\n")).unwrap();
    let err = read_pcd(&path).unwrap_err();
    assert_eq!(err.path(), Some(path.as_path()));
    let msg = err.to_string();
    assert_contains(&msg, &[&path.display().to_string(), "line 13", "field 'y'"]);

    let missing = dir.join("missing.pcd");
    let err = read_pcd(&missing).unwrap_err();
    assert!(matches!(err, CloudError::Io { .. }));
    assert_contains(&err.to_string(), &["missing.pcd"]);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn no_prefix_or_corruption_of_a_valid_file_panics() {
    let cloud = sample_cloud(5, 3, true);
    for encoding in [PcdEncoding::Ascii, PcdEncoding::Binary] {
        let bytes = encode(&cloud, encoding);
        for len in 0..bytes.len() {
            let _ = read_pcd_from(&bytes[..len]);
        }
        let mut rng = Rng::seed_from_u64(9);
        for _ in 0..3000 {
            let mut corrupt = bytes.clone();
            for _ in 0..1 + rng.index(3) {
                let i = rng.index(corrupt.len());
                corrupt[i] = match rng.index(4) {
                    0 => b' ',
                    1 => b'\n',
                    2 => b'0' + rng.index(10) as u8,
                    _ => rng.next_u64() as u8,
                };
            }
            let _ = read_pcd_from(corrupt.as_slice());
        }
    }
}

/// A file under `tests/data/`: copies of three files of the benchmark's case `h200000_N200`
/// (a 200-point rope on a table, written by the benchmark's numpy generator).
fn data_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

#[test]
fn reads_a_benchmark_file_written_by_numpy() {
    let path = data_file("h200000_N200_src.pcd");
    let cloud = read_pcd(&path).unwrap();
    assert_eq!(cloud.len(), 200);
    assert!(cloud.rgb.is_none());
    let f = |v: f32| f64::from(v);
    // The first and last data lines of the file.
    assert_eq!(cloud.points[0], [f(0.676_787), f(0.066_167), f(0.779_814)]);
    assert_eq!(
        cloud.points[199],
        [f(0.940_112), f(-0.015_588), f(0.782_287)]
    );
    let bb = cloud.bounding_box().unwrap();
    assert_eq!(bb.min, [f(0.384_355), f(-0.121_528), f(0.769_707)]);
    assert_eq!(bb.max, [f(0.940_112), f(0.149_496), f(0.785_466)]);
    // Our writer's output of it reads back identically, in both encodings.
    for encoding in [PcdEncoding::Ascii, PcdEncoding::Binary] {
        let back = read_pcd_from(encode(&cloud, encoding).as_slice()).unwrap();
        assert_eq!(back, cloud, "{encoding:?}");
    }
}
