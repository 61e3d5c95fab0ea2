# Shared by scripts/check-image and scripts/check-image-recipe (sourced, not run).
#
# debian_mirrors [MIRROR]  sets MIRROR (Debian archive) and SECURITY_MIRROR (may be empty) from
#                          the argument or this machine's apt sources (sources.list, *.list,
#                          *.sources); exits 2 when none is found.
# debian_root ROOT DEBIAN  makes a minbase Debian DEBIAN in ROOT with debootstrap from $MIRROR
#                          (reused when complete), its apt sources like the debian:DEBIAN image's.

debian_mirrors() {
    local found
    found=$(python3 - "${1:-}" <<'PY'
import glob, re, sys

# Debian suites (codenames and aliases); -updates/-security/-backports are stripped first.
DEBIAN = {"buster", "bullseye", "bookworm", "trixie", "forky", "duke", "sid", "experimental",
          "oldoldstable", "oldstable", "stable", "testing", "unstable"}


def entries():
    """(uri, suite) of every enabled binary apt source on this machine, in apt's order."""
    lists = ["/etc/apt/sources.list"] + sorted(glob.glob("/etc/apt/sources.list.d/*.list"))
    for path in lists:
        try:
            lines = open(path).read().splitlines()
        except OSError:
            continue
        for line in lines:
            line = re.sub(r"\[[^]]*\]", " ", line.split("#", 1)[0]).split()
            if len(line) >= 3 and line[0] == "deb":
                yield line[1], line[2]
    for path in sorted(glob.glob("/etc/apt/sources.list.d/*.sources")):
        try:
            text = open(path).read()
        except OSError:
            continue
        for stanza in re.split(r"\n\s*\n", text):
            fields, key = {}, None
            for line in stanza.splitlines():
                if line.startswith("#"):
                    continue
                if line[:1].isspace() and key:
                    fields[key] += " " + line.strip()
                elif ":" in line:
                    key, _, value = line.partition(":")
                    key = key.strip().lower()
                    fields[key] = value.strip()
            if "deb" not in fields.get("types", "").split():
                continue
            if fields.get("enabled", "yes").lower() == "no":
                continue
            for uri in fields.get("uris", "").split():
                for suite in fields.get("suites", "").split():
                    yield uri, suite


archive = sys.argv[1]
security = ""
for uri, suite in entries():
    base, _, pocket = suite.partition("-")
    if base not in DEBIAN:
        continue
    uri = uri.rstrip("/")
    if pocket == "security":
        security = security or uri
    elif not archive:
        archive = uri
if not archive:
    sys.exit(1)
print(archive, security)
PY
) || {
        echo "$(basename "$0"): no Debian archive in /etc/apt/sources.list{,.d/*.list,.d/*.sources};" \
             "name one with --mirror URL" >&2
        exit 2
    }
    read -r MIRROR SECURITY_MIRROR <<< "$found"
}

debian_root() {
    local root=$1 debian=$2
    command -v debootstrap >/dev/null || {
        echo "$(basename "$0"): needs debootstrap (apt-get install -y debootstrap)" >&2
        exit 2
    }
    # debootstrap removes $root/debootstrap when it finishes: if that is still there, an
    # earlier run was interrupted and the root is not usable yet.
    if [[ -x $root/usr/bin/apt-get && ! -d $root/debootstrap ]]; then
        return 0
    fi
    echo "== debootstrap $debian into $root from $MIRROR"
    debootstrap --variant=minbase "$debian" "$root" "$MIRROR"
    # debootstrap configures the release only; the debian:<release> images also have the
    # updates and security suites (sid has neither).
    if [[ $debian != sid && $debian != unstable ]]; then
        {
            echo "deb $MIRROR $debian main"
            echo "deb $MIRROR $debian-updates main"
            [[ -z $SECURITY_MIRROR ]] || echo "deb $SECURITY_MIRROR $debian-security main"
        } > "$root/etc/apt/sources.list"
    fi
}
