#!/bin/bash
# CI step of the Slurm deployment (called by .ci/run): runs local-cluster.sh --install, which
# must pass, then twice more with a passim that is made to go wrong, which must fail:
#   - the merge job changes one byte of the merged table: the byte-for-byte check must see it;
#   - the array task of shard 2 exits 3: its exit code must be read back from the controller
#     (and the merge job, which depends on it, is cancelled by Slurm).
# Prints one clear line and exits 0 when Slurm cannot be set up here (not root, packages not
# installable): the check is then skipped, not passed.
#
#   PASSIM=target/release/passim deploy/slurm/ci-check.sh
set -euo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
passim=$(realpath "${PASSIM:?set PASSIM to the passim binary}")

set +e
"$here/local-cluster.sh" --install
rc=$?
set -e
if ((rc == 77)); then
    echo "ci: SKIPPED the Slurm check (local-cluster.sh could not set up Slurm here, see above)"
    exit 0
fi
((rc == 0)) || { echo "ci: the Slurm check FAILED (exit code $rc)"; exit 1; }

fakes=$(mktemp -d /tmp/passim-slurm-fakes.XXXXXX)
trap 'rm -rf "$fakes"' EXIT
cat >"$fakes/corrupt-merge" <<EOF
#!/bin/bash
# passim, except that \`passim merge\` changes the first row of the merged samples.csv.
"$passim" "\$@" || exit
if [[ \$1 == merge ]]; then
    while [[ \$# -gt 0 && \$1 != --out ]]; do shift; done
    sed -i '2s/,completed,/,diverged,/' "\$2/samples.csv"
fi
EOF
cat >"$fakes/fail-shard-2" <<EOF
#!/bin/bash
# passim, except that shard 2 of any sweep fails.
[[ " \$* " == *" --shard 2/"* ]] && { echo "shard 2 fails on purpose" >&2; exit 3; }
exec "$passim" "\$@"
EOF
chmod +x "$fakes"/*
for fake in corrupt-merge fail-shard-2; do
    set +e
    PASSIM=$fakes/$fake "$here/local-cluster.sh" >"$fakes/$fake.log" 2>&1
    rc=$?
    set -e
    if ((rc != 1)); then
        cat "$fakes/$fake.log"
        echo "ci: local-cluster.sh with a passim that goes wrong ($fake) exited $rc, expected 1"
        exit 1
    fi
    echo "ci: local-cluster.sh with a passim that goes wrong ($fake) fails as it must: $(grep -m1 "local-cluster: FAILED" "$fakes/$fake.log")"
done
echo "ci: the Slurm check passed"
