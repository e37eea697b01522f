#!/bin/bash
# Install Debian's chromium for the browser test (test/test_viewer_browser.py), if it is missing.
#
# Never fails the build: without root, apt-get or the Debian archive the test skips and names
# the reason, which this script also leaves in log/chromium-install.log.  A test tool's own browser
# download (playwright install, puppeteer) does not work on machines without internet, so the
# system package is used.  CHROMIUM overrides the binary's path (as in the test).
CHROMIUM="${CHROMIUM:-/usr/bin/chromium}"
LOG=log/chromium-install.log  # log/ is colcon's, ignored by git
mkdir -p log
if [ -x "$CHROMIUM" ]; then
    exit 0
fi
{
    echo "$(date -u +%FT%TZ): $CHROMIUM missing; trying apt-get install chromium"
    if ! command -v apt-get >/dev/null 2>&1; then
        echo "no apt-get on this machine"
    elif [ "$(id -u)" -ne 0 ] && ! sudo -n true 2>/dev/null; then
        echo "not root and no password-less sudo: run 'sudo apt-get install chromium' yourself"
    else
        SUDO=""
        [ "$(id -u)" -ne 0 ] && SUDO="sudo -n"
        $SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -qq \
            && $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium \
            && echo "apt-get install chromium finished: $("$CHROMIUM" --version 2>&1)"
    fi
} >"$LOG" 2>&1 || true
if [ -x "$CHROMIUM" ]; then
    echo "chromium installed for the browser test ($LOG)"
else
    echo "chromium could not be installed; test/test_viewer_browser.py will skip (see $LOG):"
    tail -n 3 "$LOG" | sed 's/^/  /'
fi
exit 0
