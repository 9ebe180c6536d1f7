# Sourced by scripts/setup.sh, test.sh and bench.sh from the checkout's root: the Debian
# packages helper, and PY, the interpreter alexcore is installed in.

SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"

# Installs those of the named Debian packages that are missing (--no-install-recommends).
debian_install() {
  local missing="" p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing="$missing $p"
  done
  if [ -n "$missing" ]; then
    echo "alexcore: installing Debian packages:$missing"
    $SUDO apt-get update -q
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends $missing
  fi
}

# PEP 668: an interpreter that is not in a virtual environment and whose standard library
# holds the EXTERNALLY-MANAGED marker (Debian's /usr/bin/python3) belongs to apt, and pip
# refuses to install into it. alexcore then goes into the checkout's own .venv.
if python3 -c 'import os, sys, sysconfig
managed = os.path.exists(os.path.join(sysconfig.get_path("stdlib"), "EXTERNALLY-MANAGED"))
sys.exit(0 if managed and sys.prefix == sys.base_prefix else 1)'; then
  VENV="$PWD/.venv"
  PY="$VENV/bin/python"
else
  VENV=""
  PY="python3"
fi
