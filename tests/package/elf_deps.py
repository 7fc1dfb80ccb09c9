"""Which shared libraries the ELF files under some folders load, by `ldd`, and which of them lie
outside those folders. The system may provide glibc (with its loader, libm, libpthread, libdl,
librt), libstdc++ and libgcc: every other library must come with the package itself.

    python elf_deps.py FOLDER...   prints each library and who loads it; exits 1 on an outsider
"""
import os
import subprocess
import sys

SYSTEM = {
    "linux-vdso.so.1", "ld-linux-x86-64.so.2", "libc.so.6", "libm.so.6", "libpthread.so.0",
    "libdl.so.2", "librt.so.1", "libstdc++.so.6", "libgcc_s.so.1",
}


def elf_files(folders):
    for folder in folders:
        for parent, _, names in os.walk(folder):
            for name in sorted(names):
                path = os.path.join(parent, name)
                if os.path.islink(path) or not os.path.isfile(path):
                    continue
                with open(path, "rb") as file:
                    if file.read(4) == b"\x7fELF":
                        yield path


def resolved(path):
    """{soname: resolved path or None} as the dynamic loader resolves them for `path`."""
    # What the file itself needs: a library the test runner preloads is not one of them.
    environment = {key: value for key, value in os.environ.items() if key != "LD_PRELOAD"}
    output = subprocess.run(["ldd", path], capture_output=True, text=True, check=True, env=environment).stdout
    libraries = {}
    for line in output.splitlines():
        line = line.strip()
        if "=>" in line:
            name, _, rest = line.partition("=>")
            target = rest.strip().split(" (")[0].strip()
            libraries[name.strip()] = None if target == "not found" else os.path.realpath(target)
        elif line:
            name = line.split(" (")[0].strip()
            libraries[os.path.basename(name)] = os.path.realpath(name) if os.path.isabs(name) else None
    return libraries


def check(folders):
    """(ELF files, {library: {who loads it}}, [problems]) for the ELF files under `folders`."""
    roots = [os.path.realpath(folder) + os.sep for folder in folders]
    files = list(elf_files(folders))
    loaded = {}
    problems = []
    for path in files:
        for name, target in resolved(path).items():
            if name in SYSTEM:
                continue
            if target is None:
                problems.append(f"{path}: {name} not found")
            elif not any(target.startswith(root) for root in roots):
                problems.append(f"{path}: {name} resolves outside the package, to {target}")
            else:
                loaded.setdefault(target, set()).add(os.path.basename(path))
    return files, loaded, problems


def describe(folders):
    files, loaded, problems = check(folders)
    lines = [f"{len(files)} ELF files; the libraries they load from inside the package:"]
    lines += [f"  {library}  (by {', '.join(sorted(users))})" for library, users in sorted(loaded.items())]
    lines += [f"  PROBLEM {problem}" for problem in problems]
    return files, problems, "\n".join(lines)


if __name__ == "__main__":
    files, problems, text = describe(sys.argv[1:])
    print(text)
    sys.exit(1 if problems or not files else 0)
