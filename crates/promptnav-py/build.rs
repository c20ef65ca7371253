//! The extension module finds MuJoCo's library through an rpath, as the promptnav binary does
//! (the folder `scripts/setup.sh` fills, named by `.cargo/config.toml`), so importing it needs
//! no `LD_LIBRARY_PATH`.
fn main() {
    println!("cargo::rerun-if-env-changed=MUJOCO_DYNAMIC_LINK_DIR");
    if let Ok(dir) = std::env::var("MUJOCO_DYNAMIC_LINK_DIR") {
        println!("cargo::rustc-cdylib-link-arg=-Wl,-rpath,{dir}");
    }
}
