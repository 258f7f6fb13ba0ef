//! Links the system OpenBLAS when the `sdp` feature (clarabel's semidefinite cones) is on;
//! clarabel's `blas-src`/`lapack-src` features leave the choice of library to us. Install it
//! with `apt-get install -y libopenblas-dev`. The default build needs no system library.

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_SDP").is_some() {
        println!("cargo:rustc-link-lib=openblas");
    }
}
