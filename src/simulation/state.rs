//! Saving and restoring a simulation's full state as bytes (for FMI
//! get/set/serialize FMU state, restorable in another process).
//!
//! Layout (little endian): magic `WSPH`, format version u32, the scene as
//! TOML (u64 length + UTF-8), the scalar counters, then the particle arrays.
//! Floats are stored as raw bits, so a restored run continues bit-exactly.

use crate::error::{Error, Result};
use crate::sph::particles::{Kind, Particles};

const MAGIC: &[u8; 4] = b"WSPH";
/// Version of the byte layout.
pub const VERSION: u32 = 2;

/// Byte writer.
#[derive(Default)]
pub struct Writer(pub Vec<u8>);

impl Writer {
    /// Appends a u64.
    pub fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    /// Appends an f64 (raw bits).
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    /// Appends a length-prefixed f64 array.
    pub fn f64s(&mut self, v: &[f64]) {
        self.u64(v.len() as u64);
        for &x in v {
            self.f64(x);
        }
    }
    /// Appends a length-prefixed byte string.
    pub fn bytes(&mut self, v: &[u8]) {
        self.u64(v.len() as u64);
        self.0.extend_from_slice(v);
    }
}

/// Byte reader; every read checks the bounds.
pub struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    /// Starts reading.
    pub fn new(data: &'a [u8]) -> Self {
        Reader { data, pos: 0 }
    }
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        if self.data.len() - self.pos < n {
            return Err(Error::State("truncated state".into()));
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    /// Reads a u64.
    pub fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(
            self.take(8)?.try_into().expect("8 bytes"),
        ))
    }
    /// Reads an f64.
    pub fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_bits(self.u64()?))
    }
    /// Reads a length-prefixed f64 array.
    pub fn f64s(&mut self) -> Result<Vec<f64>> {
        let n = self.len_prefix(8)?;
        (0..n).map(|_| self.f64()).collect()
    }
    /// Reads a length-prefixed byte string.
    pub fn bytes(&mut self) -> Result<&'a [u8]> {
        let n = self.len_prefix(1)?;
        self.take(n)
    }
    fn len_prefix(&mut self, elem: usize) -> Result<usize> {
        let n = self.u64()? as usize;
        if n.checked_mul(elem)
            .is_none_or(|b| b > self.data.len() - self.pos)
        {
            return Err(Error::State("corrupt length in state".into()));
        }
        Ok(n)
    }
    /// Whether everything was read.
    pub fn done(&self) -> bool {
        self.pos == self.data.len()
    }
}

/// Writes the header and scene.
pub fn write_header(w: &mut Writer, scene_toml: &str) {
    w.0.extend_from_slice(MAGIC);
    w.0.extend_from_slice(&VERSION.to_le_bytes());
    w.bytes(scene_toml.as_bytes());
}

/// Reads the header; returns the scene TOML.
pub fn read_header<'a>(r: &mut Reader<'a>) -> Result<&'a str> {
    if r.take(4)? != MAGIC {
        return Err(Error::State("not a weirsph state (bad magic)".into()));
    }
    let v = u32::from_le_bytes(r.take(4)?.try_into().expect("4 bytes"));
    if v != VERSION {
        return Err(Error::State(format!(
            "state format version {v}, expected {VERSION}"
        )));
    }
    std::str::from_utf8(r.bytes()?).map_err(|_| Error::State("scene text is not UTF-8".into()))
}

/// Writes the particle arrays.
pub fn write_particles(w: &mut Writer, p: &Particles) {
    for v in [&p.x, &p.z, &p.u, &p.w, &p.rho, &p.mass] {
        w.f64s(v);
    }
    write_kinds(w, &p.kind);
    w.u64(p.id.len() as u64);
    for &i in &p.id {
        w.u64(i);
    }
}

/// Reads the particle arrays.
pub fn read_particles(r: &mut Reader) -> Result<Particles> {
    let mut p = Particles {
        x: r.f64s()?,
        z: r.f64s()?,
        u: r.f64s()?,
        w: r.f64s()?,
        rho: r.f64s()?,
        mass: r.f64s()?,
        ..Default::default()
    };
    p.kind = read_kinds(r)?;
    let n = r.u64()? as usize;
    if n != p.x.len() {
        return Err(Error::State("particle arrays of different lengths".into()));
    }
    p.id = (0..n).map(|_| r.u64()).collect::<Result<_>>()?;
    let len = p.x.len();
    if [
        p.z.len(),
        p.u.len(),
        p.w.len(),
        p.rho.len(),
        p.mass.len(),
        p.kind.len(),
    ]
    .iter()
    .any(|&l| l != len)
    {
        return Err(Error::State("particle arrays of different lengths".into()));
    }
    Ok(p)
}

/// Writes particle kinds as bytes.
pub fn write_kinds(w: &mut Writer, kind: &[Kind]) {
    w.bytes(&kind.iter().map(|k| *k as u8).collect::<Vec<u8>>());
}

/// Reads particle kinds written by [`write_kinds`].
pub fn read_kinds(r: &mut Reader) -> Result<Vec<Kind>> {
    r.bytes()?
        .iter()
        .map(|&b| {
            Kind::from_u8(b).ok_or_else(|| Error::State(format!("unknown particle kind {b}")))
        })
        .collect()
}
