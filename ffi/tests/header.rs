//! The committed C header `include/svrl.h` is what cbindgen generates from
//! the crate now (`cbindgen.toml`). `SVRL_BLESS=1` rewrites it instead.

use std::path::Path;

#[test]
fn committed_header_matches_cbindgen() {
    let crate_dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml"))
        .expect("ffi/cbindgen.toml parses");
    let bindings = cbindgen::Builder::new()
        .with_crate(crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut fresh = Vec::new();
    bindings.write(&mut fresh);
    let path = crate_dir.join("include/svrl.h");
    if std::env::var_os("SVRL_BLESS").is_some() {
        std::fs::write(&path, &fresh).expect("write include/svrl.h");
        return;
    }
    let committed = std::fs::read(&path).unwrap_or_default();
    assert!(
        committed == fresh,
        "ffi/include/svrl.h is not what cbindgen generates from ffi/src/lib.rs; \
         regenerate it with `SVRL_BLESS=1 cargo test -p svrl-ffi --test header` and commit it"
    );
}
