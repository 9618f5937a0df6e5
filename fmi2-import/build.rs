//! Compiles the C shim that receives the FMU's variadic log calls (Rust cannot define a C-variadic
//! function on stable).

fn main() {
    println!("cargo:rerun-if-changed=src/logger.c");
    cc::Build::new()
        .file("src/logger.c")
        .warnings(true)
        .extra_warnings(true)
        .flag_if_supported("-Wpedantic")
        .compile("hydroarm_fmi2_logger");
}
