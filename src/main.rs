//! The `prrcal` binary: the headless CLI (and, with no arguments, the TUI).

#[global_allocator]
static ALLOC: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> std::process::ExitCode {
    // .cargo/config.toml builds for x86-64-v3; say so plainly on a CPU without it rather
    // than die of an illegal instruction somewhere later.
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    if !(std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")) {
        eprintln!(
            "prrcal: this build needs a CPU with AVX2 and FMA (x86-64-v3), which this one lacks; \
             rebuild with RUSTFLAGS=\"-C target-cpu=x86-64\" cargo build --release"
        );
        return std::process::ExitCode::from(2);
    }
    prrcal::cli::main()
}
