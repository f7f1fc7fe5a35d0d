//! The sample cache: training samples decoded once (PNGs, depth codec, back-projection, crop)
//! into one compact binary file per task, memory-mapped on load so that opening costs almost
//! nothing and each sample decodes (and is verified) on demand, from any number of threads.
//!
//! Layout, little-endian: a 32-byte header (`TVVESMPL`, version u32, sample count u32, payload
//! length u64, checksum of the offset table u64), then the payload: one u64 offset per sample,
//! then the records. A record is its length u64, its checksum u64, and its body: task,
//! variation, instructions, frame, keyframe, step, proprio, action, and the cloud as per-axis
//! `lo`/`step` (f32) with u16 coordinates and u8 colours. Coordinates are thus quantised to
//! 1/65535 of the cloud's extent (15 um for RLBench's 1 m bounds, far below a stage-2 pixel's
//! 1.1 mm); colours come from 8-bit PNGs, so they are exact.

use std::fs::File;
use std::path::{Path, PathBuf};

use memmap2::Mmap;

use crate::DataError;
use crate::sample::{TargetAction, TrainingSample};

const MAGIC: &[u8; 8] = b"TVVESMPL";
const VERSION: u32 = 3;
const HEADER: usize = 32;
/// Largest u16 coordinate.
const LEVELS: f32 = 65535.0;

/// Writes `samples` to `path` atomically (temp file + rename), returning the bytes written.
pub fn write_cache(path: &Path, samples: &[TrainingSample]) -> Result<u64, DataError> {
    let table = 8 * samples.len();
    let mut records = Vec::new();
    let mut offsets = Vec::with_capacity(table);
    let mut body = Vec::new();
    for s in samples {
        offsets.extend_from_slice(&((table + records.len()) as u64).to_le_bytes());
        body.clear();
        encode_sample(s, &mut body);
        records.extend_from_slice(&(body.len() as u64).to_le_bytes());
        records.extend_from_slice(&checksum(&body).to_le_bytes());
        records.extend_from_slice(&body);
    }
    let mut file = Vec::with_capacity(HEADER + table + records.len());
    file.extend_from_slice(MAGIC);
    file.extend_from_slice(&VERSION.to_le_bytes());
    file.extend_from_slice(&(samples.len() as u32).to_le_bytes());
    file.extend_from_slice(&((table + records.len()) as u64).to_le_bytes());
    file.extend_from_slice(&checksum(&offsets).to_le_bytes());
    file.extend_from_slice(&offsets);
    file.extend_from_slice(&records);
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, &file).map_err(DataError::io(&tmp))?;
    std::fs::rename(&tmp, path).map_err(DataError::io(path))?;
    Ok(file.len() as u64)
}

/// An opened cache: header and offset table verified; records are verified when read.
pub struct SampleCache {
    path: PathBuf,
    map: Mmap,
    offsets: Vec<usize>,
}

impl SampleCache {
    /// Maps `path` and verifies its header and offset table.
    pub fn open(path: &Path) -> Result<SampleCache, DataError> {
        let file = File::open(path).map_err(DataError::io(path))?;
        // SAFETY: mapping is unsound only if the file changes while mapped. Caches are only ever
        // replaced by rename (`write_cache`), which leaves this inode untouched.
        let map = unsafe { Mmap::map(&file) }.map_err(DataError::io(path))?;
        let bad = |problem: String| DataError::Cache {
            path: path.to_path_buf(),
            problem,
        };
        if map.len() < HEADER || &map[..8] != MAGIC {
            return Err(bad("not a tvve sample cache".into()));
        }
        let word = |at: usize| u64::from_le_bytes(map[at..at + 8].try_into().expect("8 bytes"));
        let version = u32::from_le_bytes(map[8..12].try_into().expect("4 bytes"));
        if version != VERSION {
            return Err(bad(format!(
                "cache version {version}, this build reads {VERSION}: rebuild it with `tvve data cache`"
            )));
        }
        let count = u32::from_le_bytes(map[12..16].try_into().expect("4 bytes")) as usize;
        let (len, sum) = (word(16), word(24));
        let payload = &map[HEADER..];
        if payload.len() as u64 != len || 8 * count > payload.len() {
            return Err(bad(format!(
                "truncated: header says {len} payload bytes, file has {}",
                payload.len()
            )));
        }
        let table = &payload[..8 * count];
        if checksum(table) != sum {
            return Err(bad(
                "checksum mismatch in the sample index: the file is corrupt".into(),
            ));
        }
        let offsets = table
            .chunks_exact(8)
            .map(|c| u64::from_le_bytes(c.try_into().expect("8 bytes")) as usize)
            .collect();
        Ok(SampleCache {
            path: path.to_path_buf(),
            map,
            offsets,
        })
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.offsets.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.offsets.is_empty()
    }

    /// Decodes sample `i`.
    pub fn get(&self, i: usize) -> Result<TrainingSample, DataError> {
        let mut sample = TrainingSample::default();
        self.read_into(i, &mut sample)?;
        Ok(sample)
    }

    /// Decodes sample `i` into `sample`, reusing its allocations (the training loop's way: one
    /// buffer per worker, no fresh memory per sample). The record's checksum is verified.
    pub fn read_into(&self, i: usize, sample: &mut TrainingSample) -> Result<(), DataError> {
        let bad = |problem: String| DataError::Cache {
            path: self.path.clone(),
            problem,
        };
        let start = *self
            .offsets
            .get(i)
            .ok_or_else(|| bad(format!("sample {i} out of range ({} samples)", self.len())))?;
        let mut r = Reader {
            bytes: self.map[HEADER..].get(start..).unwrap_or(&[]),
        };
        let (len, sum) = (r.u64(), r.u64());
        let body = len
            .zip(sum)
            .and_then(|(len, sum)| Some((r.take(len as usize)?, sum)));
        let Some((body, sum)) = body else {
            return Err(bad(format!("sample {i} is truncated")));
        };
        if checksum(body) != sum {
            return Err(bad(format!(
                "sample {i}: checksum mismatch, the file is corrupt"
            )));
        }
        decode_sample(&mut Reader { bytes: body }, sample)
            .ok_or_else(|| bad(format!("sample {i} is malformed")))
    }

    /// Decodes every sample.
    pub fn samples(&self) -> Result<Vec<TrainingSample>, DataError> {
        (0..self.len()).map(|i| self.get(i)).collect()
    }
}

fn put_str(s: &str, out: &mut Vec<u8>) {
    out.extend_from_slice(&(s.len() as u32).to_le_bytes());
    out.extend_from_slice(s.as_bytes());
}

fn encode_sample(s: &TrainingSample, out: &mut Vec<u8>) {
    put_str(&s.task, out);
    out.extend_from_slice(&s.variation.to_le_bytes());
    out.extend_from_slice(&(s.instructions.len() as u32).to_le_bytes());
    for i in &s.instructions {
        put_str(i, out);
    }
    out.extend_from_slice(&(s.frame as u32).to_le_bytes());
    out.extend_from_slice(&(s.keyframe as u32).to_le_bytes());
    out.extend_from_slice(&(s.step as u32).to_le_bytes());
    s.proprio
        .iter()
        .for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
    s.action
        .to_vector()
        .iter()
        .for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
    let xyz = s.cloud.xyz();
    out.extend_from_slice(&(xyz.len() as u32).to_le_bytes());
    let (lo, step) = quantiser(xyz);
    lo.iter()
        .chain(&step)
        .for_each(|v| out.extend_from_slice(&v.to_le_bytes()));
    for p in xyz {
        for a in 0..3 {
            let q = ((p[a] - lo[a]) / step[a]).round().clamp(0.0, LEVELS) as u16;
            out.extend_from_slice(&q.to_le_bytes());
        }
    }
    for c in s.cloud.rgb() {
        out.extend(c.iter().map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8));
    }
}

/// Per-axis minimum and quantisation step of a cloud (step 1 on a flat or empty axis).
fn quantiser(xyz: &[[f32; 3]]) -> ([f32; 3], [f32; 3]) {
    let (lo, hi) = tvve_geom::bounding_box(xyz);
    let lo = lo.map(|v| if v.is_finite() { v } else { 0.0 });
    let step = std::array::from_fn(|a| {
        let s = (hi[a] - lo[a]) / LEVELS;
        if s > 0.0 && s.is_finite() { s } else { 1.0 }
    });
    (lo, step)
}

/// A bounds-checked cursor: every read returns `None` past the end instead of panicking.
struct Reader<'a> {
    bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        if n > self.bytes.len() {
            return None;
        }
        let (head, rest) = self.bytes.split_at(n);
        self.bytes = rest;
        Some(head)
    }
    fn array<const N: usize>(&mut self) -> Option<[u8; N]> {
        self.take(N).map(|b| b.try_into().expect("N bytes"))
    }
    fn u32(&mut self) -> Option<u32> {
        self.array().map(u32::from_le_bytes)
    }
    fn u64(&mut self) -> Option<u64> {
        self.array().map(u64::from_le_bytes)
    }
    fn i64(&mut self) -> Option<i64> {
        self.array().map(i64::from_le_bytes)
    }
    fn f32(&mut self) -> Option<f32> {
        self.array().map(f32::from_le_bytes)
    }
    fn f64(&mut self) -> Option<f64> {
        self.array().map(f64::from_le_bytes)
    }
    fn string(&mut self) -> Option<String> {
        let n = self.u32()? as usize;
        self.take(n)
            .map(|b| String::from_utf8_lossy(b).into_owned())
    }
}

fn decode_sample(r: &mut Reader, s: &mut TrainingSample) -> Option<()> {
    s.task = r.string()?;
    s.variation = r.i64()?;
    let n_instr = r.u32()? as usize;
    s.instructions.clear();
    for _ in 0..n_instr {
        s.instructions.push(r.string()?);
    }
    s.frame = r.u32()? as usize;
    s.keyframe = r.u32()? as usize;
    s.step = r.u32()? as usize;
    s.proprio = [r.f32()?, r.f32()?, r.f32()?];
    let mut a = [0.0; 9];
    for v in &mut a {
        *v = r.f64()?;
    }
    s.action = TargetAction {
        position: [a[0], a[1], a[2]],
        quaternion: [a[3], a[4], a[5], a[6]],
        gripper_open: a[7] > 0.5,
        ignore_collisions: a[8] > 0.5,
    };
    let n = r.u32()? as usize;
    let lo = [r.f32()?, r.f32()?, r.f32()?];
    let step = [r.f32()?, r.f32()?, r.f32()?];
    // What `quantiser` writes: finite, with a finite top level (else every point is inf/NaN).
    let valid =
        |a: usize| lo[a].is_finite() && step[a] > 0.0 && (lo[a] + LEVELS * step[a]).is_finite();
    if !(0..3).all(valid) {
        return None;
    }
    let xyz = r.take(n.checked_mul(6)?)?;
    let rgb = r.take(n.checked_mul(3)?)?;
    // v / 255 exactly as the PNG path computes it, by table.
    let unit: [f32; 256] = std::array::from_fn(|v| v as f32 / 255.0);
    s.cloud.resize(n);
    for (dst, p) in s.cloud.xyz_mut().iter_mut().zip(xyz.chunks_exact(6)) {
        let q = |a: usize| u16::from_le_bytes([p[2 * a], p[2 * a + 1]]) as f32;
        *dst = [
            lo[0] + q(0) * step[0],
            lo[1] + q(1) * step[1],
            lo[2] + q(2) * step[2],
        ];
    }
    for (dst, c) in s.cloud.rgb_mut().iter_mut().zip(rgb.chunks_exact(3)) {
        *dst = [
            unit[c[0] as usize],
            unit[c[1] as usize],
            unit[c[2] as usize],
        ];
    }
    Some(())
}

/// A fast 64-bit checksum (multiply-rotate over 8-byte words): catches truncation and
/// corruption, not an adversary.
fn checksum(bytes: &[u8]) -> u64 {
    const K: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut h = 0xCBF2_9CE4_8422_2325u64 ^ bytes.len() as u64;
    let mut words = bytes.chunks_exact(8);
    for w in &mut words {
        h = (h ^ u64::from_le_bytes(w.try_into().expect("8 bytes")))
            .wrapping_mul(K)
            .rotate_left(29);
    }
    for &b in words.remainder() {
        h = (h ^ b as u64).wrapping_mul(K).rotate_left(29);
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(n: usize) -> TrainingSample {
        TrainingSample {
            task: "close_jar".into(),
            variation: 3,
            instructions: vec!["close the red jar".into(), "screw the lid on".into()],
            frame: 4,
            keyframe: 9,
            step: 2,
            cloud: tvve_geom::PointCloud::new(
                (0..n).map(|i| [i as f32, 0.5, -1.0]).collect(),
                vec![[0.2, 0.4, 1.0]; n],
            )
            .unwrap(),
            proprio: [1.0, 0.04, 0.039],
            action: TargetAction {
                position: [0.1, -0.2, 0.9],
                quaternion: [0.0, 1.0, 0.0, 0.0],
                gripper_open: false,
                ignore_collisions: true,
            },
        }
    }

    #[test]
    fn round_trip_and_corruption_is_detected() {
        let dir = std::env::temp_dir().join(format!("tvve-cache-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.tvvecache");
        let samples = vec![sample(5), sample(0), sample(300)];
        write_cache(&path, &samples).unwrap();
        let cache = SampleCache::open(&path).unwrap();
        assert_eq!(cache.len(), 3);
        let back = cache.samples().unwrap();
        for (a, b) in back.iter().zip(&samples) {
            // Quantised to 1/65535 of each axis' extent (x spans n - 1 here; y, z are flat).
            let tol = (b.cloud.len().max(2) - 1) as f32 / 65535.0 * 0.5 + 1e-4;
            for (pa, pb) in a.cloud.xyz().iter().zip(b.cloud.xyz()) {
                assert!(
                    (0..3).all(|k| (pa[k] - pb[k]).abs() <= tol),
                    "{pa:?} vs {pb:?}"
                );
            }
            assert_eq!(a.cloud.len(), b.cloud.len());
            assert_eq!(
                (
                    &a.task,
                    a.variation,
                    &a.instructions,
                    a.frame,
                    a.keyframe,
                    a.step
                ),
                (
                    &b.task,
                    b.variation,
                    &b.instructions,
                    b.frame,
                    b.keyframe,
                    b.step
                )
            );
            assert_eq!((a.proprio, a.action), (b.proprio, b.action));
            for (ca, cb) in a.cloud.rgb().iter().zip(b.cloud.rgb()) {
                assert!((ca[1] - cb[1]).abs() <= 0.5 / 255.0 + 1e-6);
            }
        }
        assert!(cache.get(3).is_err());
        drop(cache);
        let mut bytes = std::fs::read(&path).unwrap();
        let last = bytes.len() - 1;
        bytes[last] ^= 1;
        std::fs::write(&path, &bytes).unwrap();
        // A flipped bit in the last record is found when that sample is read.
        let cache = SampleCache::open(&path).unwrap();
        assert!(cache.get(0).is_ok());
        let err = cache.get(2).unwrap_err().to_string();
        assert!(
            err.contains("sample 2") && err.contains("checksum"),
            "{err}"
        );
        drop(cache);
        std::fs::write(&path, &bytes[..40]).unwrap();
        assert!(SampleCache::open(&path).is_err());
        std::fs::write(&path, b"hello").unwrap();
        assert!(
            SampleCache::open(&path)
                .err()
                .unwrap()
                .to_string()
                .contains("not a tvve sample cache")
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
