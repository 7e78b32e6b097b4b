/work/main/target-pre/release/deps/cpufeatures-f243161592c932de.d: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cpufeatures-0.3.2/src/lib.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cpufeatures-0.3.2/src/x86.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cpufeatures-0.3.2/src/../README.md /work/main/target-pre/release/build/cpufeatures-54d23f18764aba63/out/feature_cfg.rs

/work/main/target-pre/release/deps/libcpufeatures-f243161592c932de.rlib: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cpufeatures-0.3.2/src/lib.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cpufeatures-0.3.2/src/x86.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cpufeatures-0.3.2/src/../README.md /work/main/target-pre/release/build/cpufeatures-54d23f18764aba63/out/feature_cfg.rs

/work/main/target-pre/release/deps/libcpufeatures-f243161592c932de.rmeta: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cpufeatures-0.3.2/src/lib.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cpufeatures-0.3.2/src/x86.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cpufeatures-0.3.2/src/../README.md /work/main/target-pre/release/build/cpufeatures-54d23f18764aba63/out/feature_cfg.rs

/root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cpufeatures-0.3.2/src/lib.rs:
/root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cpufeatures-0.3.2/src/x86.rs:
/root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cpufeatures-0.3.2/src/../README.md:
/work/main/target-pre/release/build/cpufeatures-54d23f18764aba63/out/feature_cfg.rs:

# env-dep:OUT_DIR=/work/main/target-pre/release/build/cpufeatures-54d23f18764aba63/out
