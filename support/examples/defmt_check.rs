//! Checks the text `defmt-print` decoded from the `defmt_log` firmware's
//! frames against the host's run of the same scenario
//! (`misalloc_support::scenario::defmt_log_state`): the three lines in
//! order, their text outside the numbers exactly, and every number of the
//! refusal and of the `α` and estimate line bit for bit (a decoded number is
//! `f32`'s shortest round-trip text, so parsing it gives the firmware's bits);
//! the state line must show the same `α` and estimate, and its sample count.
//! Exits non-zero, naming the first difference, on any mismatch.
//!
//! `cargo run -p misalloc-support --example defmt_check -- DECODED.txt`
//! (`embedded/run.sh` runs it on `embedded/target/report/defmt.txt`, decoded
//! with `defmt-print --log-format '{L} {s}'`)

use std::process::ExitCode;

use misalloc_support::scenario::{defmt_log_state, DEFMT_LOG_REFUSED};

/// The line with every number replaced by `#`, and the numbers.
fn split_numbers(line: &str) -> (String, Vec<String>) {
    let (mut skeleton, mut numbers) = (String::new(), Vec::new());
    let chars: Vec<char> = line.chars().collect();
    let mut k = 0;
    while k < chars.len() {
        let starts =
            chars[k].is_ascii_digit() || (chars[k] == '-' && chars.get(k + 1).is_some_and(char::is_ascii_digit));
        // A digit inside a name (`f32`) is not a number.
        let in_word = k > 0 && (chars[k - 1].is_ascii_alphanumeric() || chars[k - 1] == '_');
        if starts && !in_word {
            let mut end = k + 1;
            while end < chars.len()
                && (chars[end].is_ascii_digit()
                    || chars[end] == '.'
                    || chars[end] == 'e'
                    || chars[end] == 'E'
                    || ((chars[end] == '-' || chars[end] == '+') && matches!(chars[end - 1], 'e' | 'E')))
            {
                end += 1;
            }
            numbers.push(chars[k..end].iter().collect());
            skeleton.push('#');
            k = end;
        } else {
            skeleton.push(chars[k]);
            k += 1;
        }
    }
    (skeleton, numbers)
}

/// The decoded number as `f32` bits (`None` if it is not a number).
fn bits(text: &str) -> Option<u32> {
    text.parse::<f32>().ok().map(f32::to_bits)
}

fn check(decoded: &str) -> Result<(), String> {
    let mut mis = defmt_log_state().map_err(|e| format!("the host scenario failed: {e:?}"))?;
    let (i, f, pdfs) = DEFMT_LOG_REFUSED;
    let refused = match mis.record(i, f, &pdfs) {
        Err(e) => format!("{e:?}"),
        Ok(_) => return Err("the host accepted the sample the firmware refuses".into()),
    };
    let estimate = mis.estimate().ok_or("no estimate on the host")?;
    let alpha = *mis.alpha();
    let lines: Vec<&str> = decoded.lines().collect();
    if lines.len() != 3 {
        return Err(format!("{} decoded lines, expected 3:\n{decoded}", lines.len()));
    }
    let expected_refusal = format!("INFO  refused: {refused}");
    if lines[0] != expected_refusal {
        return Err(format!("line 1 is {:?}, expected {expected_refusal:?}", lines[0]));
    }
    // The α and estimate line: its skeleton, then each number's bits.
    let (skeleton, numbers) = split_numbers(lines[1]);
    let expected =
        "INFO  alpha Mixture { alpha: [#, #, #] } estimate Some(Estimate { value: #, standard_error: #, samples: # })";
    if skeleton != expected {
        return Err(format!("line 2 is {:?}, expected the form {expected:?}", lines[1]));
    }
    let samples = estimate.samples as f32;
    let want = [
        alpha[0],
        alpha[1],
        alpha[2],
        estimate.value,
        estimate.standard_error,
        samples,
    ];
    let names = ["α₁", "α₂", "α₃", "value", "standard_error", "samples"];
    for ((text, w), name) in numbers.iter().zip(want).zip(names) {
        if bits(text) != Some(w.to_bits()) {
            return Err(format!(
                "line 2: {name} is {text}, the host's is {w:?} (bits {:#010x})",
                w.to_bits()
            ));
        }
    }
    // The state line: the same α and estimate as line 2, the sample count.
    let state = lines[2];
    let alpha_text = &lines[1]
        [lines[1].find("Mixture {").ok_or("no Mixture")?..lines[1].find(" } estimate").ok_or("no estimate")? + 2];
    let estimator = format!(
        "estimator: RunningMoments {{ count: {}, mean: {}, ",
        estimate.samples, numbers[3]
    );
    let end = format!(" frozen: false, scale: {:?} }} }}", mis.scale_exponent());
    let checks = [
        (
            state.starts_with(
                "INFO  state SampleAllocator { config: Config { strategy: Rule(MEq), costs: [1.0, 1.0, 1.0], ",
            ),
            "its start",
        ),
        (state.contains(&format!("mixture: {alpha_text}, ")), "line 2's α"),
        (state.contains(&estimator), "line 2's estimate and count"),
        (state.ends_with(&end), "its end: the frozen flag and the unit"),
        (
            state.matches('{').count() == state.matches('}').count(),
            "balanced braces",
        ),
    ];
    for (ok, what) in checks {
        if !ok {
            return Err(format!("line 3 lacks {what}: {state:?}"));
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: defmt_check DECODED.txt");
        return ExitCode::FAILURE;
    };
    let decoded = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(e) => {
            eprintln!("defmt_check: cannot read {path}: {e}");
            return ExitCode::FAILURE;
        }
    };
    match check(&decoded) {
        Ok(()) => {
            println!("defmt_check: the 3 decoded lines match the host's run, every number of line 2 bit for bit");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("defmt_check: FAIL: {e}");
            ExitCode::FAILURE
        }
    }
}
