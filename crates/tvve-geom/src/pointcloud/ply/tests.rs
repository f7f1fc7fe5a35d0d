//! Tests of the PLY reader and writer.

use super::*;
use proptest::prelude::*;

const XYZ: &str = "property float x\nproperty float y\nproperty float z\n";

fn read(bytes: &[u8]) -> Result<PointCloud<World>, PlyError> {
    read_ply_from(bytes, Path::new("mem.ply"))
}

/// An ascii file with `n` vertices of properties `props` and body `body`.
fn ascii(n: usize, props: &str, body: &str) -> Result<PointCloud<World>, PlyError> {
    let text = format!("ply\nformat ascii 1.0\nelement vertex {n}\n{props}end_header\n{body}");
    read(text.as_bytes())
}

fn to_bytes<F: Frame>(cloud: &PointCloud<F>, format: PlyFormat) -> Vec<u8> {
    let mut out = Vec::new();
    write_ply_to(&mut out, cloud, format).unwrap();
    out
}

fn sample() -> PointCloud<World> {
    let xyz = vec![[0.0, -1.5, 2.25], [1e-7, 3.4e38, -0.1], [0.3, 0.7, 1.1]];
    let rgb = vec![[0.0, 0.5, 1.0], [0.2, 0.9, 0.333], [1.0, 1.0, 1.0]];
    PointCloud::new(xyz, rgb).unwrap()
}

/// Positions exactly equal (f32 Display round-trips, binary is bit-exact), colours to 1/255.
fn assert_same(a: &PointCloud<World>, b: &PointCloud<World>) {
    assert_eq!(a.xyz(), b.xyz());
    let (ca, cb) = (a.rgb().iter().flatten(), b.rgb().iter().flatten());
    let close = ca.zip(cb).all(|(x, y)| (x - y).abs() <= 0.5 / 255.0 + 1e-6);
    assert!(close, "{:?} vs {:?}", a.rgb(), b.rgb());
}

#[test]
fn round_trips_ascii_and_binary() {
    for format in [PlyFormat::Ascii, PlyFormat::BinaryLittleEndian] {
        assert_same(&read(&to_bytes(&sample(), format)).unwrap(), &sample());
    }
    let text = String::from_utf8(to_bytes(&sample(), PlyFormat::Ascii)).unwrap();
    assert!(
        text.starts_with("ply\nformat ascii 1.0\ncomment written by tvve\n"),
        "{text}"
    );
    assert!(text.contains("property uchar red\n") && text.ends_with("0.3 0.7 1.1 255 255 255\n"));
}

#[test]
fn reads_ascii_with_extra_properties_and_comments() {
    let text = "ply\r\nformat ascii 1.0\r\ncomment hand made\r\nobj_info scanner\r\n\
        element camera 1\r\nproperty float fx\r\nelement vertex 2\r\nproperty float x\r\nproperty float y\r\nproperty float z\r\n\
        property float nx\r\nproperty float ny\r\nproperty float nz\r\nproperty uchar red\r\n\
        property uchar green\r\nproperty uchar blue\r\nproperty uchar alpha\r\n\
        element face 1\r\nproperty list uchar int vertex_indices\r\nend_header\r\n500\r\n\
        1 2 3 0 0 1 255 0 51 128\r\n\r\n-4.5 nan inf 0 1 0 0 255 0 255\r\n3 0 1 1\r\n";
    let c = read(text.as_bytes()).unwrap();
    assert_eq!(
        (c.len(), c.xyz()[0], c.rgb()[0]),
        (2, [1.0, 2.0, 3.0], [1.0, 0.0, 0.2])
    );
    assert!(c.xyz()[1][1].is_nan() && c.xyz()[1][2] == f32::INFINITY);
    assert_eq!(c.rgb()[1], [0.0, 1.0, 0.0]);
}

#[test]
fn reads_other_colour_names_and_types() {
    let coords = "property int x\nproperty short y\nproperty double z\n";
    let rgb = "property ushort r\nproperty ushort g\nproperty ushort b\n";
    let c = ascii(1, &format!("{coords}{rgb}"), "-3 7 0.5 65535 0 0\n").unwrap();
    assert_eq!(
        (c.xyz()[0], c.rgb()[0]),
        ([-3.0, 7.0, 0.5], [1.0, 0.0, 0.0])
    );
    let rgb =
        "property float diffuse_red\nproperty float diffuse_green\nproperty float diffuse_blue\n";
    let c = ascii(1, &format!("{XYZ}{rgb}"), "1 2 3 0.25 2.0 -1\n").unwrap();
    assert_eq!(c.rgb()[0], [0.25, 1.0, 0.0]);
    let err = ascii(
        1,
        &format!("{XYZ}property int red\nproperty int green\nproperty int blue\n"),
        "",
    );
    assert!(
        matches!(err, Err(PlyError::Header { line: 7, .. })),
        "{err:?}"
    );
}

/// Binary: a scalar element before `vertex`, double coordinates, an extra float property,
/// uchar colours and a face element after the vertices.
fn hand_made_binary(big: bool) -> Vec<u8> {
    let order = if big { "big" } else { "little" };
    let mut b = format!(
        "ply\nformat binary_{order}_endian 1.0\nelement camera 1\nproperty float fx\n\
         property ushort id\nelement vertex 2\nproperty double x\nproperty double y\n\
         property double z\nproperty float intensity\nproperty uchar red\n\
         property uchar green\nproperty uchar blue\nelement face 1\n\
         property list uchar int vertex_indices\nend_header\n"
    )
    .into_bytes();
    let put = |b: &mut Vec<u8>, le: &[u8]| match big {
        true => b.extend(le.iter().rev()),
        false => b.extend(le),
    };
    put(&mut b, &500f32.to_le_bytes());
    put(&mut b, &7u16.to_le_bytes());
    for (p, c) in [
        ([0.1, -2.0, 3.5], [255, 0, 51]),
        ([1e300, 0.0, -0.25], [0, 255, 0]),
    ] {
        p.into_iter()
            .for_each(|v: f64| put(&mut b, &v.to_le_bytes()));
        put(&mut b, &99f32.to_le_bytes());
        b.extend(c);
    }
    b.extend([3, 0, 0, 0, 0]);
    b
}

#[test]
fn reads_binary_doubles_with_extra_property_both_endians() {
    for big in [false, true] {
        let c = read(&hand_made_binary(big)).unwrap();
        assert_eq!(c.xyz(), &[[0.1, -2.0, 3.5], [f32::INFINITY, 0.0, -0.25]]);
        assert_eq!(c.rgb(), &[[1.0, 0.0, 0.2], [0.0, 1.0, 0.0]]);
    }
}

/// The error and its message.
fn fails(r: Result<PointCloud<World>, PlyError>) -> (PlyError, String) {
    let err = r.unwrap_err();
    let msg = err.to_string();
    (err, msg)
}

#[test]
fn missing_colours_are_grey() {
    let c = ascii(
        2,
        &format!("{XYZ}property uchar red\n"),
        "1 2 3 9\n4 5 6 9\n",
    )
    .unwrap();
    assert_eq!(c.xyz(), &[[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
    assert_eq!(c.rgb(), &[GREY; 2]);
}

#[test]
fn truncated_binary_body_is_an_error() {
    let mut bytes = to_bytes(&sample(), PlyFormat::BinaryLittleEndian);
    bytes.truncate(bytes.len() - 5);
    let (err, msg) = fails(read(&bytes));
    assert!(matches!(err, PlyError::Truncated { .. }));
    assert_eq!(msg, "mem.ply: file ends after 2 of 3 `vertex` records");
    // A huge count is not trusted for allocation.
    let huge = format!(
        "ply\nformat binary_little_endian 1.0\nelement vertex {}\n",
        u64::MAX
    );
    let (_, msg) = fails(read(format!("{huge}{XYZ}end_header\n").as_bytes()));
    assert!(msg.ends_with(&format!("after 0 of {} `vertex` records", u64::MAX)));
}

#[test]
fn bad_ascii_number_names_the_line() {
    let (err, msg) = fails(ascii(2, XYZ, "1 2 3\n4 five 6\n"));
    assert!(matches!(
        err,
        PlyError::BadNumber {
            line: 9,
            index: 1,
            ..
        }
    ));
    assert_eq!(
        msg,
        "mem.ply: line 9: vertex 1, property `y`: `five` is not a number"
    );
    let (err, msg) = fails(ascii(2, XYZ, "1 2 3\n4 5\n"));
    assert!(matches!(err, PlyError::TokenCount { .. }));
    assert_eq!(msg, "mem.ply: line 9: vertex 1 has 2 values, expected 3");
    let (_, msg) = fails(ascii(2, XYZ, "1 2 3\n"));
    assert_eq!(msg, "mem.ply: file ends after 1 of 2 `vertex` records");
}

#[test]
fn missing_x_property_is_an_error() {
    let (err, msg) = fails(ascii(1, "property float y\nproperty float z\n", ""));
    assert!(matches!(err, PlyError::MissingProperty { .. }));
    assert_eq!(msg, "mem.ply: line 3: element `vertex` has no property `x`");
}

#[test]
fn list_property_on_vertex_is_an_error() {
    let (err, msg) = fails(ascii(
        1,
        &format!("{XYZ}property list uchar float extra\n"),
        "",
    ));
    assert!(matches!(err, PlyError::Header { line: 7, .. }), "{msg}");
    assert!(msg.contains("`extra` is a list"), "{msg}");
}

#[test]
fn garbage_header_is_an_error() {
    let ok = format!("ply\nformat ascii 1.0\nelement vertex 1\n{XYZ}end_header\n1 2 3\n");
    assert!(read(ok.as_bytes()).is_ok());
    let line_of = |bytes: &[u8]| match read(bytes) {
        Err(PlyError::Header { line, .. }) => line,
        other => panic!("{other:?}"),
    };
    assert_eq!(line_of(b"\x89PNG\r\n\x1a\n\0\0\0"), 1);
    assert_eq!(line_of(b""), 1);
    let cases = [
        ("end_header\n1 2 3\n", "", 7),
        ("vertex 1", "vertex many", 3),
        ("float y", "quad y", 5),
        ("element vertex", "element point", 7),
        ("format ascii 1.0\n", "", 6),
        ("ascii", "binary_middle_endian", 2),
        (
            "element vertex",
            "element f 1\nproperty list uchar int i\nelement vertex",
            4,
        ),
    ];
    for (from, to, line) in cases {
        assert_eq!(
            line_of(ok.replace(from, to).as_bytes()),
            line,
            "{from} -> {to}"
        );
    }
    let (_, msg) = fails(read(
        ok.replace("ascii", "binary_big_endian 2.0").as_bytes(),
    ));
    assert_eq!(
        msg,
        "mem.ply: line 2: unsupported format `binary_big_endian 2.0 1.0`"
    );
}

#[test]
fn atomic_write_leaves_no_tmp_file() {
    let dir = std::env::temp_dir().join(format!("tvve-ply-atomic-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    let path = dir.join("cloud.ply");
    write_ply(&path, &sample(), PlyFormat::Ascii).unwrap();
    let cube = sample().assume_frame::<super::super::Cube>();
    write_ply(&path, &cube, PlyFormat::BinaryLittleEndian).unwrap();
    assert_same(&read_ply(&path).unwrap(), &sample());
    let names: Vec<_> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, ["cloud.ply"]);
    // A failing write (the temp path is a folder) leaves the target as it was.
    fs::create_dir(dir.join("cloud.ply.tmp")).unwrap();
    let empty = PointCloud::<World>::default();
    let failed = write_ply(&path, &empty, PlyFormat::Ascii);
    assert!(matches!(failed, Err(PlyError::Io { .. })), "{failed:?}");
    assert_eq!(read_ply(&path).unwrap().len(), 3);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn missing_file_is_an_io_error_naming_the_path() {
    let dir = format!("tvve-ply-missing-{}", std::process::id());
    let path = std::env::temp_dir().join(dir).join("nope.ply");
    let err = read_ply(&path).unwrap_err();
    assert!(matches!(err, PlyError::Io { .. }));
    assert!(err.to_string().contains(&*path.to_string_lossy()), "{err}");
}

fn cloud_strategy() -> impl Strategy<Value = PointCloud<World>> {
    use proptest::num::f32::{NEGATIVE, NORMAL, POSITIVE, SUBNORMAL, ZERO};
    let c = || 0.0f32..=1.0;
    let point = (
        [NORMAL | SUBNORMAL | ZERO | POSITIVE | NEGATIVE; 3],
        [c(), c(), c()],
    );
    prop::collection::vec(point, 0..64).prop_map(|pts| {
        let (xyz, rgb) = pts.into_iter().unzip();
        PointCloud::new(xyz, rgb).unwrap()
    })
}

proptest! {
    #[test]
    fn prop_round_trip_both_formats(cloud in cloud_strategy()) {
        for format in [PlyFormat::Ascii, PlyFormat::BinaryLittleEndian] {
            assert_same(&read(&to_bytes(&cloud, format)).unwrap(), &cloud);
        }
    }

    #[test]
    fn prop_never_panics_on_bad_input(junk in prop::collection::vec(any::<u8>(), 0..256), cut in 0usize..400) {
        let _ = read(&junk);
        for valid in [hand_made_binary(false), to_bytes(&sample(), PlyFormat::Ascii)] {
            let _ = read(&valid[..cut.min(valid.len())]);
            let end = valid.windows(11).position(|w| w == b"end_header\n").unwrap() + 11;
            let _ = read(&[&valid[..end], &junk[..]].concat());
        }
    }
}
