#!/usr/bin/env bash
# After `source build/devel/setup.bash`, the ROS tools find every fogslam package, and
# `rostopic echo` can decode the topics the nodes publish.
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
# `rostopic echo` decodes with the Python message modules of the topics the nodes publish
# (/map, /scan, /odom, /tf).
/usr/bin/python3 -c "import nav_msgs.msg, sensor_msgs.msg, geometry_msgs.msg, tf2_msgs.msg" ||
  { echo "FAIL: the Python message modules rostopic echo needs are missing (tools/install-deps)"; exit 1; }
echo "PASS: rospack finds $(ls "$src"/packages/*/package.xml | wc -l) packages"
