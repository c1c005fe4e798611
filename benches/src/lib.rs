//! Criterion benchmarks of mamma live in `benches/`; this library is empty.
