"""``python -m hapf.worker``: a hapf worker process, for ``hapf.run``.

Inside a Python install there is no ``worker`` executable next to the
interpreter, so ``hapf.run`` tells the sweep service to start workers as
``python -m hapf.worker ARGS...``. This runs the worker's job loop (what the
``worker`` binary runs) in this process, with the arguments the service
passes (``--prefix``, ``--service``, ``--worker-id``, ``--threads``,
``--coordinator-pid``, ``--heartbeat-ms``), and exits with its status.

Like the binary, it first caps its address space at
``$HAPF_WORKER_ADDRESS_SPACE`` bytes when the service sets it (the sweep's
``[service] max_job_memory`` plus what an idle worker reserves), so that a
job whose memory estimate was wrong fails its own allocation. Unlike the
binary, such a failure ends the process by Rust's abort (SIGABRT, a retried
death) rather than the exit status the service reports as "out of memory".
It imports neither numpy nor pandas, which would reserve address space.
"""

import os
import sys

ADDRESS_SPACE_ENV = "HAPF_WORKER_ADDRESS_SPACE"


def _cap_address_space() -> None:
    """Lowers the soft RLIMIT_AS to $HAPF_WORKER_ADDRESS_SPACE (never above the hard limit)."""
    value = os.environ.get(ADDRESS_SPACE_ENV)
    if value is None:
        return
    try:
        import resource

        cap = int(value)
        soft, hard = resource.getrlimit(resource.RLIMIT_AS)
        if hard != resource.RLIM_INFINITY:
            cap = min(cap, hard)
        resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    except (ValueError, OSError, ImportError) as e:
        print(f"worker: cannot cap the address space at {value} bytes ({e}); running without the cap", file=sys.stderr)


def main(argv=None) -> int:
    """Runs the worker's job loop with ``argv`` (default ``sys.argv[1:]``); returns its exit status."""
    _cap_address_space()
    from hapf._hapf import worker_main

    return worker_main(list(sys.argv[1:] if argv is None else argv))


if __name__ == "__main__":
    sys.exit(main())
