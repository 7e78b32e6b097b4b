/work/main/target-pre/release/deps/misalloc-126792e55ae20369.d: src/lib.rs src/accumulator.rs src/allocator.rs src/budget.rs src/config.rs src/error.rs src/estimators.rs src/float.rs src/mixture.rs src/moments.rs src/rules.rs src/sample.rs src/selection.rs src/sequence.rs

/work/main/target-pre/release/deps/libmisalloc-126792e55ae20369.rlib: src/lib.rs src/accumulator.rs src/allocator.rs src/budget.rs src/config.rs src/error.rs src/estimators.rs src/float.rs src/mixture.rs src/moments.rs src/rules.rs src/sample.rs src/selection.rs src/sequence.rs

/work/main/target-pre/release/deps/libmisalloc-126792e55ae20369.rmeta: src/lib.rs src/accumulator.rs src/allocator.rs src/budget.rs src/config.rs src/error.rs src/estimators.rs src/float.rs src/mixture.rs src/moments.rs src/rules.rs src/sample.rs src/selection.rs src/sequence.rs

src/lib.rs:
src/accumulator.rs:
src/allocator.rs:
src/budget.rs:
src/config.rs:
src/error.rs:
src/estimators.rs:
src/float.rs:
src/mixture.rs:
src/moments.rs:
src/rules.rs:
src/sample.rs:
src/selection.rs:
src/sequence.rs:
