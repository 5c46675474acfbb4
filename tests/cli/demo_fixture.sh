#!/usr/bin/env bash
# The demo tests' fixture (ctest's DemoRun.Tiny): runs `softlab demo --budget
# tiny` once into <folder>, keeps what it printed in <folder>.log and its exit
# code in <folder>.exit, prints the output and exits with that code.
# Usage: demo_fixture.sh <folder> <softlab>
set -uo pipefail
folder=$1
softlab=$2
rm -rf "$folder" "$folder.log" "$folder.exit"
"$softlab" demo --budget tiny -o "$folder" >"$folder.log" 2>&1
code=$?
cat "$folder.log"
echo "$code" >"$folder.exit"
exit "$code"
