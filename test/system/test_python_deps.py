#!/usr/bin/env python3
"""Every Python module that a file under scripts/ or test/ imports comes from scripts/setup.

A fresh machine has only what scripts/setup installs. This test reads every `import` and
`from ... import` of every Python file under scripts/ and test/ (ast, at any depth: imports
inside functions and try blocks count too), finds each module's file the way /usr/bin/python3
does (importlib), asks dpkg which Debian package owns that file (`dpkg -S`), and requires that
package to be in the PACKAGES=( ... ) list parsed from scripts/setup itself, or in the
dependencies of those packages as they are installed here (Depends and Pre-Depends,
recursively, read with dpkg-query; for an alternative `a | b` the first installed one, for a
virtual package its installed providers; Recommends do not count: setup installs with
--no-install-recommends). Debian's Essential packages (bash, coreutils, ...) count as
listed: every Debian system has them, and no package declares them.

The rule holds for the standard library too, with no exception: its files belong to
python3.11's own packages (libpython3.11-stdlib, libpython3.11-minimal; a built-in module
counts as the interpreter binary's, /usr/bin/python3.11 of python3.11-minimal), which the
listed `python3` depends on. A standard module that Debian ships separately (tkinter in
python3-tk, distutils in python3-distutils, venv in python3-venv) therefore needs its package
in the list, as it should. Modules that are the project's own are exempt: a module found in
this repository (scripts/*.py imported by a sibling or by a test) or in the catkin workspace
(the generated diff_drive_can.msg).

Run by scripts/test_suite (in the sourced workspace); alone:
  /usr/bin/python3 -m pytest -q test/system/test_python_deps.py
"""
import ast
import json
import os
import re
import subprocess

REPO = os.path.realpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
SETUP = os.path.join(REPO, "scripts", "setup")
SCAN_DIRS = ("scripts", "test")
PYTHON = "/usr/bin/python3"  # the interpreter the scripts run with (a pyenv one may shadow it)
WORKSPACE_PYTHONPATH = os.path.join(REPO, "_build", "ws", "devel", "lib", "python3",
                                    "dist-packages")

# Run by /usr/bin/python3: reads [[name, optional], ...] on stdin, prints for each name its
# file, or "built-in" (resolved to the interpreter's file), or null when it cannot be found,
# or "error: ..." when finding it raised (e.g. its parent package fails to import).
# `optional` marks a name from `from X import name`, which may be an attribute, not a module.
RESOLVER = r"""
import importlib.util, json, os, sys
sys.path[:0] = json.loads(sys.argv[1])
result = {}
for name, optional in json.load(sys.stdin):
    try:
        spec = importlib.util.find_spec(name)
    except Exception as err:  # a missing parent package, or an attribute ("from X import f")
        result[name] = None if optional else "error: %s: %s" % (type(err).__name__, err)
        continue
    if spec is None:
        result[name] = None
    elif spec.origin in ("built-in", "frozen"):
        state = getattr(spec, "loader_state", None)
        filename = getattr(state, "filename", None)  # a frozen stdlib module keeps its .py
        result[name] = filename or os.path.realpath(sys.executable)
    elif spec.origin:
        result[name] = spec.origin
    else:  # a namespace package: its first directory
        result[name] = list(spec.submodule_search_locations)[0]
print(json.dumps(result))
"""


def setup_packages():
    """The Debian packages of the PACKAGES=( ... ) array in scripts/setup."""
    with open(SETUP) as f:
        text = f.read()
    match = re.search(r"^PACKAGES=\((.*?)^\)", text, re.S | re.M)
    assert match, "scripts/setup has no PACKAGES=( ... ) list"
    words = []
    for line in match.group(1).splitlines():
        words += line.split("#", 1)[0].split()
    return words


def python_files():
    """Every Python file under scripts/ and test/: *.py or a python shebang."""
    found = []
    for top in SCAN_DIRS:
        for root, dirs, files in os.walk(os.path.join(REPO, top)):
            dirs[:] = sorted(d for d in dirs if d != "__pycache__")
            for name in sorted(files):
                path = os.path.join(root, name)
                if name.endswith(".py"):
                    found.append(path)
                    continue
                try:
                    with open(path, "rb") as f:
                        first = f.readline()
                except OSError:
                    continue
                if first.startswith(b"#!") and b"python" in first:
                    found.append(path)
    return found


def imports_of(path):
    """[(module, line, optional)] of every absolute import in the file."""
    with open(path) as f:
        tree = ast.parse(f.read(), filename=path)
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno, False) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.module, node.lineno, False))
            found += [(node.module + "." + alias.name, node.lineno, True)
                      for alias in node.names if alias.name != "*"]
    return found


def own_module_names(files):
    """Top-level names of the project's own modules (files and packages under the scan dirs)."""
    names = set()
    for path in files:
        names.add(os.path.splitext(os.path.basename(path))[0])
        if os.path.basename(path) == "__init__.py":
            names.add(os.path.basename(os.path.dirname(path)))
    return names


def resolve(modules):
    """{module: file or None or "error: ..."} as /usr/bin/python3 finds them."""
    proc = subprocess.run([PYTHON, "-c", RESOLVER, json.dumps([WORKSPACE_PYTHONPATH])],
                          input=json.dumps(sorted(modules)), stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, universal_newlines=True, timeout=300)
    assert proc.returncode == 0, "%s could not resolve the modules:\n%s" % (PYTHON, proc.stderr)
    return json.loads(proc.stdout.strip().splitlines()[-1])


def owners(paths):
    """{path: [package, ...]} from one `dpkg -S` call; a path no package owns is absent.

    Debian 12 is merged-/usr while dpkg may record a file under /lib or /bin: a path not found
    as given is looked up under its other spelling and its real path too.
    """
    candidates = {}
    for path in paths:
        spellings = [path, os.path.realpath(path)]
        for spelling in list(spellings):
            for merged in ("/bin/", "/sbin/", "/lib/", "/lib64/"):
                if spelling.startswith("/usr" + merged):
                    spellings.append(spelling[len("/usr"):])
                elif spelling.startswith(merged):
                    spellings.append("/usr" + spelling)
        candidates[path] = list(dict.fromkeys(spellings))
    queries = sorted({s for spellings in candidates.values() for s in spellings})
    proc = subprocess.run(["dpkg", "-S"] + queries, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, universal_newlines=True, timeout=300)
    owned = {}
    for line in proc.stdout.splitlines():
        if line.startswith("diversion ") or ": " not in line:
            continue
        packages, owned_path = line.split(": ", 1)
        owned.setdefault(owned_path, []).extend(
            p.strip().split(":")[0] for p in packages.split(","))
    result = {}
    for path, spellings in candidates.items():
        for spelling in spellings:
            if spelling in owned:
                result[path] = owned[spelling]
                break
    return result


def installed_packages():
    """{package: (depends, provides, essential)} of the installed packages (dpkg-query)."""
    fmt = "${Package}\t${Status}\t${Depends}\t${Pre-Depends}\t${Provides}\t${Essential}\n"
    out = subprocess.run(["dpkg-query", "-W", "-f", fmt], stdout=subprocess.PIPE,
                         universal_newlines=True, check=True, timeout=300).stdout
    packages = {}
    for line in out.splitlines():
        fields = line.split("\t")
        if len(fields) != 6 or not fields[1].endswith(" installed"):
            continue
        name, _, depends, pre_depends, provides, essential = fields
        groups = [g for g in (depends + "," + pre_depends).split(",") if g.strip()]
        alternatives = [[package_name(a) for a in g.split("|")] for g in groups]
        packages[name] = (alternatives, [package_name(p) for p in provides.split(",")
                                         if p.strip()], essential == "yes")
    return packages


def package_name(relation):
    """`python3:any (>= 3.11)` -> `python3`."""
    return relation.strip().split(" ")[0].split("(")[0].split(":")[0]


def dependency_closure(roots, packages):
    """roots, the Essential packages (on every Debian system, never declared as dependencies:
    bash, coreutils, ...) and everything they depend on as installed here (see the module doc)."""
    providers = {}
    for name, (_, provides, _) in packages.items():
        for virtual in provides:
            providers.setdefault(virtual, []).append(name)
    closure = set()
    todo = list(roots) + [name for name, (_, _, essential) in packages.items() if essential]
    while todo:
        name = todo.pop()
        if name in closure or name not in packages:
            continue
        closure.add(name)
        for group in packages[name][0]:
            for alternative in group:
                if alternative in packages:
                    todo.append(alternative)
                    break
                if alternative in providers:
                    todo += providers[alternative]
                    break
    return closure


def test_setup_lists_only_installed_packages():
    packages = setup_packages()
    assert len(packages) > 10, "PACKAGES parsed from scripts/setup: %s" % packages
    installed = installed_packages()
    missing = [p for p in packages if p not in installed]
    assert not missing, ("scripts/setup lists packages that are not installed (run scripts/setup;"
                         " or a misspelt name): %s" % " ".join(missing))


def test_every_imported_module_comes_from_a_listed_package():
    files = python_files()
    assert any(f.startswith(os.path.join(REPO, "scripts") + os.sep) for f in files)
    assert any(f.startswith(os.path.join(REPO, "test") + os.sep) for f in files)
    own = own_module_names(files)
    importers = {}  # module -> [(file, line, optional)]
    for path in files:
        for module, line, optional in imports_of(path):
            if module.split(".")[0] in own:
                continue
            importers.setdefault(module, []).append((os.path.relpath(path, REPO), line, optional))
    requests = [[m, all(opt for _, _, opt in where)] for m, where in importers.items()]
    files_of = resolve(requests)

    listed = setup_packages()
    closure = dependency_closure(listed, installed_packages())
    external = {m: f for m, f in files_of.items()
                if f and not f.startswith("error: ")
                and not os.path.realpath(f).startswith(REPO + os.sep)
                and not os.path.realpath(f).startswith(os.path.realpath(WORKSPACE_PYTHONPATH))}
    owned = owners(sorted(set(external.values())))

    problems = []
    for module in sorted(importers):
        path = files_of.get(module)
        where = ", ".join("%s:%d" % (f, line) for f, line, _ in importers[module])
        if path is None:
            if not all(opt for _, _, opt in importers[module]):
                problems.append("module %s (imported by %s) is not installed: %s finds no such"
                                " module; add its Debian package to scripts/setup's PACKAGES"
                                % (module, where, PYTHON))
        elif path.startswith("error: "):
            problems.append("module %s (imported by %s) cannot be found: %s"
                            % (module, where, path[len("error: "):]))
        elif module in external:
            packages = owned.get(path)
            if not packages:
                problems.append("module %s (imported by %s): its file %s belongs to no Debian"
                                " package (installed by hand?)" % (module, where, path))
            elif not any(p in closure for p in packages):
                problems.append("module %s (imported by %s): its file %s is in Debian package %s,"
                                " which is neither in scripts/setup's PACKAGES nor a dependency"
                                " of one of them" % (module, where, path, " or ".join(packages)))
    assert not problems, "\n".join(problems)
    # Not vacuous: the scan reached modules of packages beyond the interpreter's own.
    assert any(not p.startswith(("libpython3", "python3."))
               for packages in owned.values() for p in packages), owned
