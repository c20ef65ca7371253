//! The extension module finds MuJoCo's library through its rpath, so importing it needs no
//! `LD_LIBRARY_PATH`: first `$ORIGIN/../mujoco`, the `mujoco` package installed beside
//! `promptnav` by `pip install` (a dependency; its folder holds `libmujoco.so.3.17.0`), then
//! the folder it was linked from (`.deps/mujoco/lib` of `scripts/setup.sh`, named by
//! `.cargo/config.toml`, for the editable build of `scripts/python-setup.sh`).
fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    println!("cargo::rustc-cdylib-link-arg=-Wl,-rpath,$ORIGIN/../mujoco");
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo::rustc-cdylib-link-arg=-Wl,-rpath,{dir}");
    }
}
