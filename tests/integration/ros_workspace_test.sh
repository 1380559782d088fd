#!/usr/bin/env bash
# After `source build/devel/setup.bash`, the ROS tools find every fogslam package.
# usage: ros_workspace_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
src="$1"; build="$2"
# shellcheck disable=SC1091
set +u
source "$build/devel/setup.bash"
set -u
for xml in "$src"/packages/*/package.xml; do
  pkg=$(sed -n 's:.*<name>\(.*\)</name>.*:\1:p' "$xml")
  found=$(rospack find "$pkg")
  [ "$found" = "$(dirname "$xml")" ] || { echo "FAIL: rospack find $pkg gave '$found'"; exit 1; }
done
echo "PASS: rospack finds $(ls "$src"/packages/*/package.xml | wc -l) packages"
