//! Compiles the one piece of C twincar needs: the FMI 2.0 logger callback is variadic (printf
//! style), which stable Rust cannot define, so a C shim formats the message and hands it on.
fn main() {
    println!("cargo:rerun-if-changed=src/fmi/logger.c");
    cc::Build::new()
        .file("src/fmi/logger.c")
        .compile("twincar_fmi_logger");
}
