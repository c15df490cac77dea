//! Generates the raw MuJoCo 2.2.2 bindings from the system headers (Debian's `libmujoco-dev`)
//! and links `libmujoco`. Any missing prerequisite fails the build with one line that names the
//! Debian packages to install, instead of a clang backtrace.

use std::env;
use std::path::{Path, PathBuf};

const INSTALL_HINT: &str = "install the Debian packages `libmujoco-dev` and `libclang-dev` \
     (sudo apt-get install -y libmujoco-dev libclang-dev), or set MUJOCO_INCLUDE_DIR / MUJOCO_LIB_DIR";

fn fail(msg: &str) -> ! {
    eprintln!("error: {msg}; {INSTALL_HINT}");
    std::process::exit(1);
}

fn main() {
    println!("cargo:rerun-if-changed=wrapper.h");
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=MUJOCO_INCLUDE_DIR");
    println!("cargo:rerun-if-env-changed=MUJOCO_LIB_DIR");
    println!("cargo:rerun-if-env-changed=LIBCLANG_PATH");

    let include_dir = env::var_os("MUJOCO_INCLUDE_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/usr/include"));
    let header = include_dir.join("mujoco").join("mujoco.h");
    if !header.is_file() {
        fail(&format!("MuJoCo header {} not found", header.display()));
    }
    println!("cargo:rerun-if-changed={}", header.display());
    for h in ["mjmodel.h", "mjdata.h", "mjtnum.h", "mjexport.h"] {
        println!(
            "cargo:rerun-if-changed={}",
            include_dir.join("mujoco").join(h).display()
        );
    }

    if let Some(lib_dir) = env::var_os("MUJOCO_LIB_DIR") {
        println!(
            "cargo:rustc-link-search=native={}",
            Path::new(&lib_dir).display()
        );
    } else if !Path::new("/usr/lib/x86_64-linux-gnu/libmujoco.so").exists()
        && !Path::new("/usr/lib/libmujoco.so").exists()
        && !Path::new("/usr/lib/aarch64-linux-gnu/libmujoco.so").exists()
    {
        fail("libmujoco.so not found in the system library directories");
    }
    println!("cargo:rustc-link-lib=dylib=mujoco");

    // bindgen panics (deep inside clang-sys) when libclang cannot be loaded; turn that into the
    // one readable line instead of a backtrace.
    std::panic::set_hook(Box::new(|_| {}));
    let generated = std::panic::catch_unwind(|| {
        bindgen::Builder::default()
            .header("wrapper.h")
            .clang_arg(format!("-I{}", include_dir.display()))
            .allowlist_function("mj_.*|mju_.*")
            .allowlist_type("mjt.*|mj[A-Z].*")
            .allowlist_var("mjVERSION_HEADER|mjNWARNING|mju_user_.*|mjMINVAL|mjPI")
            // MuJoCo's C ints (jnt_type, warning ids, ...) are read as plain integer constants:
            // a Rust enum holding an out-of-range value would be undefined behaviour.
            .default_enum_style(bindgen::EnumVariation::Consts)
            .prepend_enum_name(false)
            // The error handler unwinds out of MuJoCo (see src/mj/handlers.rs), so every C
            // function and callback pointer is declared "C-unwind".
            .override_abi(bindgen::Abi::CUnwind, ".*")
            .derive_default(true)
            .layout_tests(true)
            .parse_callbacks(Box::new(bindgen::CargoCallbacks::new()))
            .generate()
    });
    let _ = std::panic::take_hook();
    let bindings = match generated {
        Ok(Ok(b)) => b,
        Ok(Err(e)) => fail(&format!(
            "bindgen could not parse {}: {e}",
            header.display()
        )),
        Err(_) => fail("libclang could not be loaded by bindgen"),
    };
    let out = PathBuf::from(env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    if let Err(e) = bindings.write_to_file(out.join("bindings.rs")) {
        fail(&format!("cannot write the generated bindings: {e}"));
    }
}
