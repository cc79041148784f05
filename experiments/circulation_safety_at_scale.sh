#!/bin/sh
# Safety at scale for the circulation class (issue 19): `ceiling` at its
# defaults (circulation on) from 1,000 seeded random starts on each of the
# thesis square, the U-room and the forest; every start must be reached with
# clearance > 0, and any that is not is listed with its reason. About 3,000
# rollouts plus three fast-marching solves: minutes on two cores.
set -e
cd "$(dirname "$0")/.."
exec cargo test --release -p hapf-worker --test circulation_safety -- --ignored --nocapture --test-threads 1
