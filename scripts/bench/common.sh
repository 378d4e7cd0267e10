# Sourced by the bench scripts: sets root (the checkout), shared (../shared) and exe (the release
# binary), pins SCOTCH to one thread (so that MUMPS's orderings, and the paths, repeat), and
# `bench_inputs FILE` stops the script when the binary is missing (exit 2) or FILE, a file of
# ../shared the bench needs, is not there (a skip, exit 0).
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
shared="$root/../shared"
exe="$root/target/release/predgait"
export SCOTCH_PTHREAD_NUMBER=1

bench_inputs() {
  [[ -x $exe ]] || { echo "build first: cargo build --release -p predgait" >&2; exit 2; }
  [[ -f $1 ]] || { echo "SKIP: $1 not found" >&2; exit 0; }
}
