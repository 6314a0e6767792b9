#!/usr/bin/env bash
# cmake --install of a built tree into a fresh prefix, then what a user does with it: a project of their own
# finds the learning core with find_package(rqf) and runs RQF updates; the installed rqf-train runs the installed
# smoke config with the installed Ant model; the installed rqf-launch starts the rqf-learner installed beside it.
#
#   install_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
source_dir=$1 build_dir=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
prefix="$work/prefix"

cmake --install "$build_dir" --prefix "$prefix" > "$work/install.log"
for f in bin/rqf-launch bin/rqf-learner bin/rqf-actor bin/rqf-train bin/rqf-ctl bin/rqf-export bin/rqf-render lib/cmake/rqf/rqfConfig.cmake \
         include/rqf/common/learning/td_update.h share/rqf/configs/smoke.textproto share/rqf/assets/ant.xml \
         share/rqf/profiles/local.xml; do
  [ -e "$prefix/$f" ] || { echo "not installed: $f"; exit 1; }
done
echo "installed: bin, lib/cmake/rqf, include/rqf, share/rqf"

# The multi-host deployment: the discovery server's wrapper and the systemd units, which name this prefix's
# programs (not a path of another prefix).
[ -x "$prefix/libexec/rqf/run-discovery-server.sh" ] || { echo "not installed: libexec/rqf/run-discovery-server.sh"; exit 1; }
for unit in rqf-learner.service rqf-actor@.service rqf-discovery.service rqf.env.example; do
  [ -f "$prefix/share/rqf/systemd/$unit" ] || { echo "not installed: share/rqf/systemd/$unit"; exit 1; }
  if grep -n '@RQF_\|/usr/local' "$prefix/share/rqf/systemd/$unit"; then
    echo "share/rqf/systemd/$unit names a path that is not this prefix's"; exit 1
  fi
done
grep -q "exec $prefix/bin/rqf-learner " "$prefix/share/rqf/systemd/rqf-learner.service" ||
  { echo "rqf-learner.service does not start $prefix/bin/rqf-learner"; exit 1; }
grep -q "exec $prefix/bin/rqf-actor " "$prefix/share/rqf/systemd/rqf-actor@.service" ||
  { echo "rqf-actor@.service does not start $prefix/bin/rqf-actor"; exit 1; }
grep -q "^ExecStart=$prefix/libexec/rqf/run-discovery-server.sh " "$prefix/share/rqf/systemd/rqf-discovery.service" ||
  { echo "rqf-discovery.service does not start $prefix/libexec/rqf/run-discovery-server.sh"; exit 1; }
grep -q "^RQF_DDS_PROFILES_DIR=$prefix/share/rqf/profiles$" "$prefix/share/rqf/systemd/rqf.env.example" ||
  { echo "rqf.env.example does not name $prefix/share/rqf/profiles"; exit 1; }
echo "installed: libexec/rqf/run-discovery-server.sh and share/rqf/systemd/ with this prefix's paths"

# A project of the user's own, against the installed package only.
cmake -S "$source_dir/tests/build/consumer" -B "$work/consumer" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$work/consumer-configure.log" 2>&1 ||
  { cat "$work/consumer-configure.log"; exit 1; }
cmake --build "$work/consumer" > "$work/consumer-build.log" 2>&1 || { cat "$work/consumer-build.log"; exit 1; }
"$work/consumer/one_rqf_update"
echo "find_package(rqf): a consumer built and trained with rqf::core"

# The installed programs, from another folder, with nothing of the source tree named: the model they load is
# the installed one (the source tree's would be found too, so the test asks the actor which it read).
cd "$work"
unset RQF_ASSET_DIR
"$prefix/bin/rqf-train" --config "$prefix/share/rqf/configs/smoke.textproto" --run-dir "$work/run" --no-progress \
  --log-level info > "$work/train.log" 2>&1 || { tail -20 "$work/train.log"; exit 1; }
grep -q "share/rqf/assets/ant.xml" "$work/train.log" ||
  { echo "the installed rqf-train did not read the installed model:"; grep -i 'model' "$work/train.log"; exit 1; }
echo "the installed rqf-train ran the installed smoke config with the installed model"
"$prefix/bin/rqf-launch" --help | grep -q -- "--learner-bin TEXT=$prefix/bin/rqf-learner" ||
  { echo "the installed rqf-launch does not default to the installed rqf-learner:"; "$prefix/bin/rqf-launch" --help | grep -- --learner-bin; exit 1; }
echo "the installed rqf-launch starts the installed rqf-learner and rqf-actor"
