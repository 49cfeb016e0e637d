#!/usr/bin/env bash
# Builds the Debian package with CPack, unpacks it into a temporary root and checks that the
# binaries, the .desktop file, the icon, the AppStream metadata, the copyright file, the
# changelog and both man pages are where they belong, that the dependencies came from
# shlibdeps, that the packaged programs run, and that lintian reports no error or warning.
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
         usr/share/metainfo/io.github.monoscope.Monoscope.metainfo.xml \
         usr/share/doc/monoscope/copyright usr/share/doc/monoscope/changelog.gz \
         usr/share/man/man1/monoscope.1.gz usr/share/man/man1/monoscope-cli.1.gz; do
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
# The man pages hold the programs' help (they are generated from it).
zcat "$root/usr/share/man/man1/monoscope-cli.1.gz" | grep -q "localize" ||
  { echo "monoscope-cli.1 lacks the commands' help"; fail=1; }
zcat "$root/usr/share/man/man1/monoscope.1.gz" | grep -q -- "screenshot" ||
  { echo "monoscope.1 lacks the options"; fail=1; }
# The licence in the package matches the repository's LICENSE and the AppStream metadata.
grep -q "^License: Expat" "$root/usr/share/doc/monoscope/copyright" || { echo "copyright: no Expat (MIT) licence"; fail=1; }
if command -v lintian >/dev/null; then
  # --fail-on: any error or warning fails (info and pedantic tags are printed, not fatal).
  lintian --fail-on error,warning "$deb" || { echo "lintian: errors or warnings above"; fail=1; }
else
  echo "lintian not installed (scripts/setup.sh installs it)"; fail=1
fi
[ $fail -eq 0 ] && echo "deb package OK"
exit $fail
