#!/usr/bin/env bash
# The Debian packages (scripts/package): armlab-controller from the controller-only build in
# CONTROLLER_BUILD (controller_only_build.sh leaves it), armlab-host from BUILD. Checks each
# package's file list against the expected one, its control fields, conffiles and
# maintainer scripts, and runs lintian: every tag it reports must be one explained below.
# Prints the listings. Usage: packages.sh SOURCE_DIR BUILD CONTROLLER_BUILD OUT
set -euo pipefail
src="$1"
build="$2"
controller_build="$3"
out="$4"
fail=0
bad() { echo "packages: $*" >&2; fail=1; }

rm -rf "$out"
ARMLAB_BUILD_DIR="$build" "$src/scripts/package" --controller-build "$controller_build" \
  --out "$out" >"$out.log" 2>&1 || { cat "$out.log" >&2; echo "packages: scripts/package failed" >&2; exit 1; }
arch="$(dpkg --print-architecture)"
controller="$(ls "$out"/armlab-controller_*_"$arch".deb)"
host="$(ls "$out"/armlab-host_*_"$arch".deb)"

# The files of a package (type, mode, owner, path), directories left out.
files() { dpkg-deb -c "$1" | awk '$1 !~ /^d/ {print $1, $2, $6}' | sed 's| \./| /|' | sort -k3; }
expect_files() {
  local deb="$1"
  shift
  local got
  got="$(files "$deb" | awk '{print $3}')"
  if [ "$got" != "$(printf '%s\n' "$@" | sort)" ]; then
    bad "$(basename "$deb") holds:"$'\n'"$got"$'\n'"expected:"$'\n'"$(printf '%s\n' "$@" | sort)"
  fi
}
echo "packages: $(basename "$controller") ($(du -k "$controller" | cut -f1) KiB)"
files "$controller"
echo "packages: $(basename "$host") ($(du -k "$host" | cut -f1) KiB)"
files "$host"

expect_files "$controller" /etc/armlab/rx200.yaml /lib/systemd/system/armlab-controller.service \
  /lib/udev/rules.d/99-armlab-u2d2.rules /usr/bin/armlab-controller /usr/bin/armlab-dxl \
  /usr/share/doc/armlab-controller/README.md /usr/share/doc/armlab-controller/copyright \
  /usr/share/doc/armlab-controller/changelog.Debian.gz
expect_files "$host" /usr/bin/armlab-host /usr/bin/armlab-hil \
  /usr/share/armlab/config/board.yaml /usr/share/armlab/config/camera.yaml \
  /usr/share/armlab/config/rx200.yaml /usr/share/armlab/config/vision.yaml \
  /usr/share/armlab/config/scenes/demo.yaml \
  /usr/share/doc/armlab-host/README.md /usr/share/doc/armlab-host/copyright \
  /usr/share/doc/armlab-host/changelog.Debian.gz
files "$controller" | grep ' /usr/bin/' | grep -qv '^-rwxr-xr-x root/root' && bad "a binary is not 0755 root/root"
for deb in "$controller" "$host"; do
  # Stripped: no debug sections left in the binaries.
  tmp="$(mktemp -d)"
  dpkg-deb -x "$deb" "$tmp"
  for exe in "$tmp"/usr/bin/*; do
    readelf -S "$exe" | grep -q '\.debug_info' && bad "$(basename "$exe") is not stripped"
  done
  rm -rf "$tmp"
done

# Control fields, conffiles and maintainer scripts of armlab-controller.
field() { dpkg-deb -f "$1" "$2"; }
[ "$(field "$controller" Package)" = armlab-controller ] || bad "Package: $(field "$controller" Package)"
depends="$(field "$controller" Depends)"
echo "packages: armlab-controller Depends: $depends"
for d in adduser init-system-helpers libprotobuf32 libyaml-cpp0.7 libspdlog1.10 libssl3 libc6; do
  case "$depends" in *"$d"*) ;; *) bad "Depends lacks $d: $depends" ;; esac
done
case "$depends" in *opencv*|*apriltag*) bad "Depends names OpenCV or libapriltag: $depends" ;; esac
echo "packages: armlab-host Depends: $(field "$host" Depends)"
case "$(field "$host" Depends)" in *libopencv*) ;; *) bad "armlab-host does not depend on OpenCV" ;; esac
control="$(mktemp -d)"
dpkg-deb -e "$controller" "$control"
[ "$(cat "$control/conffiles")" = /etc/armlab/rx200.yaml ] || bad "conffiles: $(cat "$control/conffiles")"
grep -q 'adduser --system --group .* armlab' "$control/postinst" || bad "postinst adds no system user"
grep -q 'adduser --quiet armlab dialout' "$control/postinst" || bad "postinst does not put armlab in dialout"
grep -q 'deb-systemd-helper enable armlab-controller.service' "$control/postinst" || bad "postinst does not enable the service"
grep -qE 'systemctl (--system )?(start|restart)|deb-systemd-invoke (start|restart)' "$control/postinst" &&
  bad "postinst starts the service"
for s in postinst prerm postrm; do
  [ "$(stat -c %a "$control/$s")" = 755 ] || bad "$s mode $(stat -c %a "$control/$s")"
  sh -n "$control/$s" || bad "$s: shell syntax"
done
rm -rf "$control"

# lintian: each tag that stays, and why (anything else fails the test).
#   no-manual-page                 the programs document themselves (--help); no man pages yet
#   initial-upload-closes-no-bugs  the changelog's one entry closes no Debian bug: the packages
#                                  are built locally, not uploaded to Debian (no ITP)
allowed='^(no-manual-page|initial-upload-closes-no-bugs)$'
for deb in "$controller" "$host"; do
  report="$(lintian --no-cfg --tag-display-limit 0 "$deb" 2>&1 || true)"
  echo "packages: lintian $(basename "$deb"):"
  echo "$report" | sed 's/^/  /'
  tags="$(echo "$report" | sed -n 's/^[EWIPX]: [^ ]*: \([^ ]*\).*/\1/p' | sort -u)"
  for t in $tags; do
    [[ "$t" =~ $allowed ]] || bad "lintian $(basename "$deb"): $t is not an explained tag"
  done
done
if [ "$fail" -ne 0 ]; then exit 1; fi
echo "packages: both packages hold what they should; lintian reports only explained tags"
