//! Sealed FMU-state bytes, shared by the FMI 2.0 and FMI 3.0 shells: a
//! tag naming the interface, a format version, the phase the state was
//! taken in, the model's state bytes ([`crate::ffi::model::Model::save`])
//! and a checksum, so that corrupted, truncated or foreign bytes are
//! refused before anything is restored.

/// Format version of sealed FMU states; bump it when the layout of the
/// seal or of [`crate::ffi::model::Model::save`] changes.
pub const STATE_FORMAT_VERSION: u32 = 1;
/// magic, version, phase, payload length.
const SEAL_HEAD: usize = 8 + 4 + 4 + 8;
/// The checksum after the payload.
const SEAL_TAIL: usize = 8;

/// FNV-1a 64 of `bytes` (the checksum of a sealed state).
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// `magic` (8 bytes), the format version (u32 LE), `phase` (u32 LE), the
/// length (u64 LE) of `model`, `model`, and the FNV-1a 64 (u64 LE) of
/// everything before it.
pub(crate) fn seal(magic: &[u8; 8], phase: u8, model: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(SEAL_HEAD + model.len() + SEAL_TAIL);
    out.extend_from_slice(magic);
    out.extend_from_slice(&STATE_FORMAT_VERSION.to_le_bytes());
    out.extend_from_slice(&u32::from(phase).to_le_bytes());
    out.extend_from_slice(&(model.len() as u64).to_le_bytes());
    out.extend_from_slice(model);
    let sum = fnv1a64(&out);
    out.extend_from_slice(&sum.to_le_bytes());
    out
}

/// The phase and the model bytes of bytes [`seal`]ed with `magic`; an
/// error for anything else (another interface `what`, another format
/// version, truncated, padded, corrupted).
pub(crate) fn unseal<'a>(
    magic: &[u8; 8],
    what: &str,
    bytes: &'a [u8],
) -> Result<(u8, &'a [u8]), String> {
    let n = bytes.len();
    if n < SEAL_HEAD + SEAL_TAIL {
        return Err(format!("truncated FMU state ({n} bytes)"));
    }
    if &bytes[..8] != magic {
        return Err(format!("not a weirsph {what} FMU state"));
    }
    let u32_at = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().expect("4 bytes"));
    let version = u32_at(8);
    if version != STATE_FORMAT_VERSION {
        return Err(format!(
            "FMU state format version {version}; this FMU reads version {STATE_FORMAT_VERSION}"
        ));
    }
    let len = u64::from_le_bytes(bytes[16..24].try_into().expect("8 bytes"));
    let expected = usize::try_from(len)
        .ok()
        .and_then(|l| l.checked_add(SEAL_HEAD + SEAL_TAIL));
    if expected != Some(n) {
        return Err(format!(
            "FMU state of {n} bytes, its header says {} (truncated or padded)",
            len.saturating_add((SEAL_HEAD + SEAL_TAIL) as u64)
        ));
    }
    let (body, tail) = bytes.split_at(n - SEAL_TAIL);
    let sum = u64::from_le_bytes(tail.try_into().expect("8 bytes"));
    if fnv1a64(body) != sum {
        return Err("FMU state checksum mismatch (corrupted bytes)".into());
    }
    let phase = u8::try_from(u32_at(12)).map_err(|_| "bad phase in the FMU state")?;
    Ok((phase, &body[SEAL_HEAD..]))
}
