# The shared opening of the case scripts (sourced, after `set -euo pipefail`): the repository
# root as working directory, a release build, the binary in $bin, and a temporary directory
# $work removed on exit.
cd "$(dirname "${BASH_SOURCE[0]}")/.."
cargo build --release -q -p coordinator
bin=target/release/bubblefsi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
