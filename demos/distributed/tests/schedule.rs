//! The schedule without MPI: a run whose chunks are sampled by any number of
//! workers and whose states travel as checkpoints is the serial run, bit for
//! bit.

use distributed::{decode, encode, fold_round, fresh, result_line, sample_chunk, serial, Schedule};

/// The schedule as `workers` processes would run it: worker `w` samples
/// chunks `w, w + workers, …` of each round, every state crosses a
/// "process boundary" as bytes, and the fold is in chunk order.
fn as_workers(schedule: &Schedule, workers: usize) -> String {
    let mut global = fresh().unwrap();
    for (start, end) in schedule.rounds() {
        let mut received: Vec<(usize, Vec<u8>)> = Vec::new();
        for w in 0..workers {
            let copy = decode(&encode(&global)).unwrap();
            for c in (start..end).filter(|c| c % workers == w) {
                received.push((c, encode(&sample_chunk(schedule, &copy, c).unwrap())));
            }
        }
        received.sort_by_key(|(c, _)| *c);
        let chunks: Vec<_> = received.iter().map(|(_, b)| decode(b).unwrap()).collect();
        fold_round(&mut global, &chunks).unwrap();
    }
    result_line(&global)
}

#[test]
fn any_number_of_workers_gives_the_serial_bits() {
    let schedule = Schedule {
        chunks: 12,
        chunk_samples: 512,
        sync_every: 4,
    };
    let want = result_line(&serial(&schedule).unwrap());
    for workers in [1, 2, 3, 4, 5] {
        assert_eq!(as_workers(&schedule, workers), want, "{workers} workers");
    }
}
