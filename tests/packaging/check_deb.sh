#!/usr/bin/env bash
# Builds the Debian package with CPack, unpacks it into a temporary root and checks that the
# binaries, the .desktop file, the icon and the AppStream metadata are where they belong, that
# the dependencies came from shlibdeps, and that the packaged CLI runs.
set -euo pipefail
build=${1:?usage: check_deb.sh BUILD_DIR}
cd "$build"
root=$(mktemp -d)
trap 'rm -rf "$root" "$build/_pkg"' EXIT
rm -rf _pkg && mkdir _pkg
cpack -G DEB -B "$build/_pkg" >/dev/null
deb=$(ls _pkg/*.deb)
echo "package: $deb"
dpkg-deb -x "$deb" "$root"
fail=0
for f in usr/bin/monoscope usr/bin/monoscope-cli \
         usr/share/applications/io.github.monoscope.Monoscope.desktop \
         usr/share/icons/hicolor/scalable/apps/io.github.monoscope.Monoscope.svg \
         usr/share/metainfo/io.github.monoscope.Monoscope.metainfo.xml; do
  if [ -e "$root/$f" ]; then echo "ok: /$f"; else echo "MISSING: /$f"; fail=1; fi
done
[ -x "$root/usr/bin/monoscope" ] || { echo "monoscope not executable"; fail=1; }
depends=$(dpkg-deb -f "$deb" Depends)
echo "Depends: $depends"
for lib in libqt5widgets5 libvtk9.1 libc6 libstdc++6; do
  case "$depends" in *"$lib"*) ;; *) echo "Depends lacks $lib (shlibdeps not run?)"; fail=1;; esac
done
if command -v desktop-file-validate >/dev/null; then
  desktop-file-validate "$root/usr/share/applications/io.github.monoscope.Monoscope.desktop" || fail=1
fi
if command -v appstreamcli >/dev/null; then
  appstreamcli validate --no-net --explain "$root/usr/share/metainfo/io.github.monoscope.Monoscope.metainfo.xml" || fail=1
fi
"$root/usr/bin/monoscope-cli" motion --from 0 0 0 --to 0 1 0 --samples 3 --seed 1 >/dev/null || { echo "packaged monoscope-cli does not run"; fail=1; }
"$root/usr/bin/monoscope" --help >/dev/null || { echo "packaged monoscope does not run"; fail=1; }
[ $fail -eq 0 ] && echo "deb package OK"
exit $fail
