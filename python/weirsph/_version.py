# Overwritten with the crate's version (Cargo.toml) by python/build_wheel.sh.
__version__ = "0.0.0+unbuilt"
