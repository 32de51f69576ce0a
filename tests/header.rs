//! `include/weirsph.h` must be exactly what cbindgen generates from
//! `src/ffi/c_api.rs` with `cbindgen.toml`. When the C API changes,
//! regenerate it with
//!
//! ```text
//! WEIRSPH_BLESS=1 cargo test --test header
//! ```

use std::path::Path;

fn generate() -> Vec<u8> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(root.join("cbindgen.toml")).expect("cbindgen.toml");
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        .with_src(root.join("src/ffi/c_api.rs"))
        .generate()
        .expect("cbindgen failed on src/ffi/c_api.rs")
        .write(&mut out);
    out
}

#[test]
fn header_is_current() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("include/weirsph.h");
    let fresh = generate();
    if std::env::var_os("WEIRSPH_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &fresh).unwrap();
        eprintln!("wrote {}", path.display());
        return;
    }
    let current = std::fs::read(&path).unwrap_or_default();
    assert!(
        current == fresh,
        "{} is stale or missing: regenerate it with `WEIRSPH_BLESS=1 cargo test --test header`",
        path.display()
    );
}

#[test]
fn header_exports_only_the_c_api() {
    let text = String::from_utf8(generate()).unwrap();
    assert!(
        !text.contains("fmi2"),
        "FMI functions leaked into the C header"
    );
    for f in [
        "weirsph_create",
        "weirsph_free",
        "weirsph_advance_to",
        "weirsph_save_state",
        "weirsph_restore_state",
        "weirsph_last_error",
        "WEIRSPH_OK",
        "WEIRSPH_UNSTABLE",
        "typedef struct WeirsphSim WeirsphSim;",
    ] {
        assert!(text.contains(f), "{f} missing from the header");
    }
}
