"""macOS, built here and inspected, not run: every FMU (and so the SSP) carries the current
x86_64-apple-darwin and aarch64-apple-darwin builds (FMI 3.0: binaries/x86_64-darwin and
binaries/aarch64-darwin; FMI 2.0: binaries/darwin64, one universal binary of both), and each
library is, read from its Mach-O load commands by this file itself (the format of
<mach-o/loader.h> and <mach-o/fat.h>), a 64-bit dylib of the right CPU that

- exports exactly the fmi2*/fmi3* functions the linux64 library exports (its export trie, which
  is what dlsym searches, and its symbol table's defined externals), and no others;
- loads no library but /usr/lib/libSystem.B.dylib, names itself @rpath/libdropjump_fmu.dylib
  (not a path of this machine), and needs macOS 10.12 (x86-64) or 11.0 (Apple Silicon);
- is position-independent: __TEXT at address 0 and never writable, no relocation entries (all
  rebasing is dyld's), and has no symbols but its exports and imports (stripped);
- on Apple Silicon, which runs no unsigned arm64 code, carries an ad-hoc code signature whose
  page hashes match the file.

llvm-objdump (Debian's llvm) reads the same files as an independent check of the exports and
the libraries loaded. `bash scripts/setup.sh` installs what building and checking need (lld,
zig from PyPI, the Rust targets, llvm). Nothing here is skipped: a missing file or tool fails.
"""

import hashlib
import re
import struct
import subprocess
import zipfile
from pathlib import Path

import pytest

from conftest import FMU_PATH, FMU3_PATH, FOOT_SHANK_PATH, FOOT_SHANK3_PATH, REPO, SSP_PATH, packaged_fmus
from test_aarch64_linux import dynamic_exports
from test_win64 import STANDARD_FUNCTIONS, need_tool

LINUX64_BUILD = REPO / "target" / "release" / "libdropjump_fmu.so"
BUILDS = {
    "x86_64-darwin": REPO / "target" / "x86_64-apple-darwin" / "release" / "libdropjump_fmu.dylib",
    "aarch64-darwin": REPO / "target" / "aarch64-apple-darwin" / "release" / "libdropjump_fmu.dylib",
}

# <mach-o/loader.h>, <mach/machine.h>, <mach-o/fat.h>
MH_MAGIC_64, FAT_MAGIC = 0xFEEDFACF, 0xCAFEBABE
CPU_TYPE = {"x86_64-darwin": 0x01000007, "aarch64-darwin": 0x0100000C}
MH_DYLIB = 6
MH_DYLDLINK, MH_TWOLEVEL, MH_PIE = 0x4, 0x80, 0x200000
LC_SEGMENT_64, LC_SYMTAB, LC_DYSYMTAB = 0x19, 0x2, 0xB
LC_LOAD_DYLIB, LC_ID_DYLIB, LC_LOAD_WEAK_DYLIB = 0xC, 0xD, 0x80000018
LC_REEXPORT_DYLIB, LC_LAZY_LOAD_DYLIB, LC_LOAD_UPWARD_DYLIB = 0x8000001F, 0x20, 0x80000023
LC_DYLD_INFO, LC_DYLD_INFO_ONLY, LC_DYLD_EXPORTS_TRIE = 0x22, 0x80000022, 0x80000033
LC_VERSION_MIN_MACOSX, LC_BUILD_VERSION, LC_CODE_SIGNATURE = 0x24, 0x32, 0x1D
LOADS = {LC_LOAD_DYLIB, LC_LOAD_WEAK_DYLIB, LC_REEXPORT_DYLIB, LC_LAZY_LOAD_DYLIB,
         LC_LOAD_UPWARD_DYLIB}
PLATFORM_MACOS = 1
N_STAB, N_TYPE, N_EXT, N_SECT, N_UNDF = 0xE0, 0x0E, 0x01, 0x0E, 0x00
VM_PROT_WRITE = 0x2
# <Kernel/kern/cs_blobs.h>: the embedded signature and its code directory.
CSMAGIC_EMBEDDED_SIGNATURE, CSMAGIC_CODEDIRECTORY = 0xFADE0CC0, 0xFADE0C02
CS_ADHOC, CS_HASHTYPE_SHA256 = 0x2, 2

MINIMUM_MACOS = {"x86_64-darwin": (10, 12, 0), "aarch64-darwin": (11, 0, 0)}
INSTALL_NAME = "@rpath/libdropjump_fmu.dylib"
LIBSYSTEM = "/usr/lib/libSystem.B.dylib"


def c_string(data, at):
    return data[at:data.index(b"\0", at)].decode()


def version(packed):
    """X.Y.Z of a Mach-O version word (xxxx.yy.zz in nibbles)."""
    return packed >> 16, (packed >> 8) & 0xFF, packed & 0xFF


def uleb128(data, at):
    value, shift = 0, 0
    while True:
        byte = data[at]
        at += 1
        value |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            return value, at


def export_trie(data, offset, size):
    """The names of the export trie at data[offset:offset+size] (dyld's format: each node is a
    ULEB128 size of its terminal information, the information, a child count, then per child a
    NUL-terminated edge string and the ULEB128 offset of the child)."""
    trie = data[offset:offset + size]
    names, stack = [], [(0, "")]
    while stack:
        node, prefix = stack.pop()
        terminal, at = uleb128(trie, node)
        if terminal:
            names.append(prefix)
        at += terminal
        children = trie[at]
        at += 1
        for _ in range(children):
            edge = c_string(trie, at)
            at += len(edge.encode()) + 1
            child, at = uleb128(trie, at)
            stack.append((child, prefix + edge))
    return names


class MachO:
    """What these tests read of a thin 64-bit little-endian Mach-O file."""

    def __init__(self, data):
        self.data = data
        (self.magic, self.cputype, self.cpusubtype, self.filetype, ncmds, _, self.flags,
         _) = struct.unpack_from("<IiiIIIII", data, 0)
        assert self.magic == MH_MAGIC_64, f"magic {self.magic:#x} is not MH_MAGIC_64"
        self.cputype &= 0xFFFFFFFF
        self.commands = []
        at = 32
        for _ in range(ncmds):
            cmd, size = struct.unpack_from("<II", data, at)
            self.commands.append((cmd, at, size))
            at += size

    def each(self, *cmds):
        return [(cmd, at) for cmd, at, _ in self.commands if cmd in cmds]

    def dylib_name(self, at):
        (name_offset,) = struct.unpack_from("<I", self.data, at + 8)
        return c_string(self.data, at + name_offset)

    def loaded(self):
        return [self.dylib_name(at) for _, at in self.each(*LOADS)]

    def install_name(self):
        ids = self.each(LC_ID_DYLIB)
        assert len(ids) == 1
        return self.dylib_name(ids[0][1])

    def exports(self):
        tries = self.each(LC_DYLD_INFO, LC_DYLD_INFO_ONLY, LC_DYLD_EXPORTS_TRIE)
        assert len(tries) == 1, "not one export trie"
        cmd, at = tries[0]
        if cmd == LC_DYLD_EXPORTS_TRIE:
            offset, size = struct.unpack_from("<II", self.data, at + 8)
        else:  # rebase, bind, weak bind, lazy bind, export: (offset, size) each
            offset, size = struct.unpack_from("<II", self.data, at + 8 + 4 * 8)
        return export_trie(self.data, offset, size)

    def symbols(self):
        """(name, n_type) of every nlist_64 entry of the symbol table."""
        ((_, at),) = self.each(LC_SYMTAB)
        symoff, nsyms, stroff, _ = struct.unpack_from("<IIII", self.data, at + 8)
        found = []
        for i in range(nsyms):
            strx, n_type = struct.unpack_from("<IB", self.data, symoff + 16 * i)
            found.append((c_string(self.data, stroff + strx), n_type))
        return found

    def segments(self):
        """{segname: (vmaddr, maxprot, initprot)}"""
        found = {}
        for _, at in self.each(LC_SEGMENT_64):
            name = self.data[at + 8:at + 24].rstrip(b"\0").decode()
            vmaddr, _, _, _, maxprot, initprot = struct.unpack_from("<QQQQii", self.data, at + 24)
            found[name] = (vmaddr, maxprot, initprot)
        return found

    def minimum_macos(self):
        for cmd, at in self.each(LC_BUILD_VERSION, LC_VERSION_MIN_MACOSX):
            if cmd == LC_BUILD_VERSION:
                platform, minos = struct.unpack_from("<II", self.data, at + 8)
                assert platform == PLATFORM_MACOS
                return version(minos)
            return version(struct.unpack_from("<I", self.data, at + 8)[0])
        raise AssertionError("no minimum macOS version")

    def relocations(self):
        ((_, at),) = self.each(LC_DYSYMTAB)
        fields = struct.unpack_from("<18I", self.data, at + 8)
        return fields[14] + fields[16]  # nextrel, nlocrel

    def code_signature(self):
        """(flags, identifier, pages whose SHA-256 matches, pages) of the ad-hoc signature."""
        signatures = self.each(LC_CODE_SIGNATURE)
        assert len(signatures) == 1, "no code signature"
        dataoff, datasize = struct.unpack_from("<II", self.data, signatures[0][1] + 8)
        blob = self.data[dataoff:dataoff + datasize]
        magic, _, count = struct.unpack_from(">III", blob, 0)
        assert magic == CSMAGIC_EMBEDDED_SIGNATURE
        for i in range(count):
            _, offset = struct.unpack_from(">II", blob, 12 + 8 * i)
            if struct.unpack_from(">I", blob, offset)[0] != CSMAGIC_CODEDIRECTORY:
                continue
            # magic, length, version, flags, hashOffset, identOffset, nSpecialSlots,
            # nCodeSlots, codeLimit, hashSize, hashType, platform, pageSize (log2)
            (_, _, _, flags, hash_offset, ident_offset, _, n_code, code_limit, hash_size,
             hash_type, _, page_shift) = struct.unpack_from(">IIIIIIIIIBBBB", blob, offset)
            assert hash_type == CS_HASHTYPE_SHA256 and hash_size == 32
            page = 1 << page_shift
            assert n_code == -(-code_limit // page) and code_limit == dataoff
            good = sum(
                hashlib.sha256(self.data[k * page:min((k + 1) * page, code_limit)]).digest()
                == blob[offset + hash_offset + 32 * k:offset + hash_offset + 32 * (k + 1)]
                for k in range(n_code))
            return flags, c_string(blob, offset + ident_offset), good, n_code
        raise AssertionError("no code directory")


def fat_slices(data):
    """[(cputype, bytes)] of a universal binary (big-endian fat_header and fat_arch)."""
    magic, count = struct.unpack_from(">II", data, 0)
    assert magic == FAT_MAGIC, "not a universal binary"
    slices = []
    for i in range(count):
        cputype, _, offset, size, align = struct.unpack_from(">iiIII", data, 8 + 20 * i)
        assert offset % (1 << align) == 0
        slices.append((cputype & 0xFFFFFFFF, data[offset:offset + size]))
    return slices


@pytest.fixture(scope="module")
def builds():
    for path in BUILDS.values():
        assert path.is_file(), f"{path}: run `cargo run --release -- package` " \
            "(`bash scripts/setup.sh` installs lld, zig and the Rust targets)"
    return {platform: MachO(path.read_bytes()) for platform, path in BUILDS.items()}


# Each FMU's binaries/ folders: one per platform (FMI 3.0), darwin64 for both Macs (FMI 2.0).
FOLDERS = {2: {"linux64", "win64", "aarch64-linux", "darwin64"},
           3: {"x86_64-linux", "x86_64-windows", "aarch64-linux", "x86_64-darwin",
               "aarch64-darwin"}}


def test_every_fmu_carries_every_platform_and_the_current_macos_builds(tmp_path, builds):
    archives = packaged_fmus(tmp_path)
    assert len(archives) == 6
    current = {platform: path.read_bytes() for platform, path in BUILDS.items()}
    for label, (path, fmi) in archives.items():
        identifier = Path(path).stem
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
            folders = {n.split("/")[1] for n in names if n.startswith("binaries/")}
            assert folders == FOLDERS[fmi], f"{label} carries {sorted(folders)}"
            if fmi == 3:
                for platform, data in current.items():
                    assert z.read(f"binaries/{platform}/{identifier}.dylib") == data, \
                        f"{label}: {platform} is not the current build"
            else:
                slices = fat_slices(z.read(f"binaries/darwin64/{identifier}.dylib"))
                assert slices == [(CPU_TYPE[p], current[p])
                                  for p in ("x86_64-darwin", "aarch64-darwin")], \
                    f"{label}: darwin64 is not the two current builds"


@pytest.mark.parametrize("platform", sorted(BUILDS))
def test_dylib_is_a_64_bit_library_of_its_cpu_loading_only_libsystem(builds, platform,
                                                                      measured):
    lib = builds[platform]
    assert lib.cputype == CPU_TYPE[platform]
    assert lib.filetype == MH_DYLIB
    assert lib.flags & MH_DYLDLINK and lib.flags & MH_TWOLEVEL
    assert not lib.flags & MH_PIE  # meaningful for executables only; a dylib is always slid
    assert lib.loaded() == [LIBSYSTEM]
    assert lib.install_name() == INSTALL_NAME
    assert lib.minimum_macos() == MINIMUM_MACOS[platform]
    text_vmaddr, text_max, text_init = lib.segments()["__TEXT"]
    assert text_vmaddr == 0
    assert not (text_max | text_init) & VM_PROT_WRITE, "__TEXT is writable (text relocations)"
    assert lib.relocations() == 0
    objdump = subprocess.run([need_tool("llvm-objdump"), "--macho", "--dylibs-used",
                              str(BUILDS[platform])], check=True, capture_output=True,
                             text=True).stdout
    used = re.findall(r"^\s+(\S+) \(compatibility version", objdump, re.M)
    assert used == [INSTALL_NAME, LIBSYSTEM], objdump
    measured(f"{platform}: {len(lib.data)} bytes, CPU type {lib.cputype:#x}, minimum macOS "
             f"{'.'.join(map(str, lib.minimum_macos()))}, loads {', '.join(lib.loaded())}")


@pytest.mark.parametrize("platform", sorted(BUILDS))
def test_dylib_exports_exactly_the_fmi_functions_linux64_exports(builds, platform, measured):
    lib = builds[platform]
    expected = {"_" + name for name in dynamic_exports(LINUX64_BUILD)}
    assert {"_" + name for name in STANDARD_FUNCTIONS} == expected
    exports = lib.exports()
    assert len(exports) == len(set(exports))
    assert set(exports) == expected, \
        f"beyond linux64: {sorted(set(exports) - expected)[:10]} ({len(set(exports) - expected)}), " \
        f"missing: {sorted(expected - set(exports))}"
    symbols = [(name, t) for name, t in lib.symbols() if not t & N_STAB]
    defined = {name for name, t in symbols if t & N_EXT and t & N_TYPE == N_SECT}
    assert defined == expected
    local = [name for name, t in symbols if not t & N_EXT]
    assert local == [], f"not stripped: {len(local)} local symbols"
    undefined = {name for name, t in symbols if t & N_TYPE == N_UNDF}
    assert len(symbols) == len(defined) + len(undefined)
    trie = subprocess.run([need_tool("llvm-objdump"), "--macho", "--exports-trie",
                           str(BUILDS[platform])], check=True, capture_output=True,
                          text=True).stdout
    assert set(re.findall(r"^0x[0-9A-Fa-f]+\s+(\S+)", trie, re.M)) == expected
    measured(f"{platform}: {len(exports)} exports (trie and symbol table), "
             f"{len(undefined)} imports, no other symbols")


def test_apple_silicon_dylib_carries_a_valid_ad_hoc_signature(builds, measured):
    flags, identifier, good, pages = builds["aarch64-darwin"].code_signature()
    assert flags & CS_ADHOC
    assert identifier == "libdropjump_fmu.dylib"
    assert good == pages
    measured(f"aarch64-darwin: ad-hoc signature, {pages} pages of SHA-256 all matching")
