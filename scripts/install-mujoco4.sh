#!/bin/sh
# Installs the MuJoCo C library and headers of PyPI's `mujoco-core` wheel
# (the current release, 4.2.0 by default) into PREFIX, for implab to build
# against instead of Debian's MuJoCo 2.2.2.
#
#   scripts/install-mujoco4.sh PREFIX [VERSION]
#
# Afterwards PREFIX holds
#   include/mujoco/*.h                  the C headers (mujoco.h, mjrender.h, ...)
#   lib/libmujoco.so.VERSION            the library (its soname is this file name)
#   lib/libmujoco.so -> libmujoco.so.VERSION
# and implab builds against it with
#   MUJOCO_INCLUDE_DIR=PREFIX/include MUJOCO_LIB_DIR=PREFIX/lib \
#     CARGO_TARGET_DIR=target/mj4 cargo build --release
# (`cargo test` and `cargo run` find the library by themselves; a binary run
# directly needs LD_LIBRARY_PATH=PREFIX/lib).
#
# Needs python3 with pip and network access to PyPI. The wheel of CPython 3.12
# for this machine's architecture is fetched whatever the local Python is
# (the C library inside is the same in every wheel of a release).
set -eu

if [ $# -lt 1 ] || [ $# -gt 2 ]; then
    echo "usage: $0 PREFIX [VERSION]   (VERSION defaults to 4.2.0)" >&2
    exit 2
fi
prefix=$1
version=${2:-4.2.0}

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

python3 -m pip download --quiet --no-deps --only-binary=:all: \
    --platform "manylinux_2_28_$(uname -m)" --python-version 3.12 --implementation cp \
    --dest "$tmp" "mujoco-core==$version"
wheel=$(ls "$tmp"/mujoco_core-"$version"-*.whl)

mkdir -p "$prefix/include" "$prefix/lib"
python3 - "$wheel" "$prefix" "$version" <<'EOF'
import os, shutil, sys, zipfile

wheel, prefix, version = sys.argv[1:]
lib = f"libmujoco.so.{version}"
found_lib = False
with zipfile.ZipFile(wheel) as z:
    for name in z.namelist():
        if name.startswith("mujoco/include/mujoco/") and name.endswith(".h"):
            dest = os.path.join(prefix, "include", "mujoco", os.path.basename(name))
        elif name == f"mujoco/{lib}":
            dest = os.path.join(prefix, "lib", lib)
            found_lib = True
        else:
            continue
        os.makedirs(os.path.dirname(dest), exist_ok=True)
        with z.open(name) as src, open(dest, "wb") as out:
            shutil.copyfileobj(src, out)
if not found_lib:
    sys.exit(f"{wheel} holds no mujoco/{lib}")
EOF
chmod 755 "$prefix/lib/libmujoco.so.$version"
ln -sf "libmujoco.so.$version" "$prefix/lib/libmujoco.so"

echo "MuJoCo $version installed in $prefix. Build implab against it with:"
echo "  MUJOCO_INCLUDE_DIR=$prefix/include MUJOCO_LIB_DIR=$prefix/lib CARGO_TARGET_DIR=target/mj4 cargo build --release"
echo "and run a binary of that build with LD_LIBRARY_PATH=$prefix/lib."
