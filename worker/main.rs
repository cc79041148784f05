//! The `worker` binary: started by `coordinator run`, one per worker slot.
//! See `hapf_worker::service::job_loop` (and `worker --help`).

fn main() {
    std::process::exit(hapf_worker::service::job_loop::main_with_args(std::env::args().skip(1)));
}
