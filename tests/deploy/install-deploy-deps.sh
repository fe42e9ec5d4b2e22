#!/bin/sh
# Install the Debian packages of deploy/debian-packages-deploy.txt that are
# missing (CI runs as root on a fresh Debian 12). nginx's package would
# start the system service: a temporary policy-rc.d forbids that, since the
# tests run nginx as a plain process. Uses sudo when not root; when neither
# works, says what to install and exits 0 so the tests report what they
# cannot check.
set -u
here=$(cd "$(dirname "$0")" && pwd)
list="$here/../../deploy/debian-packages-deploy.txt"
missing=""
for p in $(grep -v '^#' "$list"); do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing="$missing $p"
done
[ -z "$missing" ] && exit 0
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then SUDO=sudo
    else echo "install-deploy-deps: not root; please: apt-get install$missing" >&2; exit 0; fi
fi
echo "install-deploy-deps: installing:$missing" >&2
prc=/usr/sbin/policy-rc.d
made=0
if [ ! -e "$prc" ]; then
    printf '#!/bin/sh\nexit 101\n' | $SUDO tee "$prc" >/dev/null && $SUDO chmod 0755 "$prc" && made=1
fi
$SUDO apt-get update -qq >/dev/null 2>&1 || true
# shellcheck disable=SC2086
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends $missing >/dev/null
rc=$?
[ "$made" -eq 1 ] && $SUDO rm -f "$prc"
[ $rc -eq 0 ] || echo "install-deploy-deps: apt-get install failed ($rc)" >&2
exit 0
