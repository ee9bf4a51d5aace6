# Release: scripts/release, the one command that builds the release FMUs on a developer's Debian
# machine, run here in a Debian 12 container (the packages it installs: Debian's Rust with its
# standard library sources, MinGW-w64, llvm-14, wine 8; zig from PyPI). It builds the Linux,
# Windows and macOS binaries on Linux, checks each (exports, libraries, machine, no build path),
# packages MRDamper.fmu (FMI 2.0) and MRDamper-fmi3.fmu (FMI 3.0), runs the Windows binary under
# wine against the Linux one and fmpy on both FMUs. The macOS binaries are built and inspected,
# not run (docs/platforms.md).
name: release

on:
  push:
    tags: ["v*"]
  workflow_dispatch:

permissions:
  contents: write

jobs:
  release:
    runs-on: ubuntu-24.04
    container: debian:12
    steps:
      # what a fresh Debian image lacks and scripts/setup does not install: git for the checkout
      # and for build_fmu.py's snapshot of it, a C compiler, curl for the Rust toolchain, gh
      - name: base packages
        run: |
          apt-get update -qq
          apt-get install -y -qq --no-install-recommends git ca-certificates curl build-essential \
            python3 python3-venv gh >/dev/null
      - uses: actions/checkout@v4
      - name: mark the checkout safe for git (the container's root does not own it)
        run: git config --global --add safe.directory "$GITHUB_WORKSPACE"
      - uses: dtolnay/rust-toolchain@stable
        with:
          components: rustfmt, clippy
      # the Linux binary as every test runs it (scripts/setup installs libclang-dev and libblas3
      # and creates .venv)
      - name: test command
        run: scripts/test
      - name: release build and its tests
        run: scripts/release
      - name: both FMUs hold a binary for each platform, in their version's folder names
        run: |
          for f in binaries/linux64/MRDamper.so binaries/win64/MRDamper.dll binaries/darwin64/MRDamper.dylib; do
            python3 -m zipfile -l target/fmu/MRDamper.fmu | grep -q "^$f " || { echo "MRDamper.fmu lacks $f"; exit 1; }
          done
          for f in binaries/x86_64-linux/MRDamper.so binaries/x86_64-windows/MRDamper.dll \
                   binaries/x86_64-darwin/MRDamper.dylib binaries/aarch64-darwin/MRDamper.dylib; do
            python3 -m zipfile -l target/fmu/MRDamper-fmi3.fmu | grep -q "^$f " || { echo "MRDamper-fmi3.fmu lacks $f"; exit 1; }
          done
      - uses: actions/upload-artifact@v4
        with:
          name: MRDamper-fmus
          path: |
            target/fmu/MRDamper.fmu
            target/fmu/MRDamper-fmi3.fmu
      - uses: actions/upload-artifact@v4
        if: always()
        with:
          name: platform-tests
          path: target/platforms-test/summary.md
          if-no-files-found: ignore
      - name: attach to the release
        if: startsWith(github.ref, 'refs/tags/')
        env:
          GH_TOKEN: ${{ github.token }}
        run: |
          gh release create "$GITHUB_REF_NAME" target/fmu/MRDamper.fmu target/fmu/MRDamper-fmi3.fmu --generate-notes \
            || gh release upload "$GITHUB_REF_NAME" target/fmu/MRDamper.fmu target/fmu/MRDamper-fmi3.fmu --clobber
