//! Rewrite `rust/customized/paper5.rs`, the customized model of the reference robot, from the
//! general kernels:
//!
//! ```text
//! cargo run --release --features codegen --bin generate-customized
//! ```
//!
//! `cargo test --release generated_model_is_current` checks that the checked-in file is what
//! this writes.

fn main() -> std::io::Result<()> {
    let (source, counts) = faultarm::codegen::paper5_source();
    std::fs::write(faultarm::codegen::PAPER5_PATH, source)?;
    eprintln!("wrote {}: {counts:?}", faultarm::codegen::PAPER5_PATH);
    Ok(())
}
