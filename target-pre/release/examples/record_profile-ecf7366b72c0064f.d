/work/main/target-pre/release/examples/record_profile-ecf7366b72c0064f.d: examples/record_profile.rs

/work/main/target-pre/release/examples/record_profile-ecf7366b72c0064f: examples/record_profile.rs

examples/record_profile.rs:
