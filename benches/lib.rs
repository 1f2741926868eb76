//! The benchmark package's library: empty. The benchmarks are `steps.rs` (`cargo bench
//! -p househelper-bench`).
