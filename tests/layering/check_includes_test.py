"""scripts/check-includes on small trees made here, and on the repository itself."""
import importlib.machinery
import importlib.util
import pathlib
import tempfile
import unittest

ROOT = pathlib.Path(__file__).resolve().parents[2]
loader = importlib.machinery.SourceFileLoader("check_includes", str(ROOT / "scripts" / "check-includes"))
spec = importlib.util.spec_from_loader("check_includes", loader)
check_includes = importlib.util.module_from_spec(spec)
loader.exec_module(check_includes)


def tree(files):
    """A temporary repository holding `files` (path: text)."""
    folder = tempfile.TemporaryDirectory()
    for path, text in files.items():
        target = pathlib.Path(folder.name) / path
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(text)
    return folder


# low <- mid <- top, and side used only privately by mid.
LAYERS = {
    "src/low/CMakeLists.txt": "divcam_subsystem(low DEPS opencv_core)\n",
    "src/side/CMakeLists.txt": "divcam_subsystem(side)\n",
    "src/mid/CMakeLists.txt": "# a comment naming divcam_top\ndivcam_subsystem(mid\n  DEPS divcam_low Eigen3::Eigen\n  PRIVATE_DEPS divcam_side)\n",
    "src/top/CMakeLists.txt": "divcam_subsystem(top DEPS divcam_mid)\n",
    "tests/low/CMakeLists.txt": "divcam_tests(low DEPS divcam_side)\n",
    "include/divcam/low/low.hpp": "#pragma once\n",
    "include/divcam/side/side.hpp": "#pragma once\n",
    "include/divcam/mid/mid.hpp": '#pragma once\n#include "divcam/low/low.hpp"\n',
    "src/mid/mid.cpp": '#include "divcam/mid/mid.hpp"\n#include "divcam/side/side.hpp"\n',
    "include/divcam/top/top.hpp": '#pragma once\n#include "divcam/low/low.hpp"  // through mid\n',
    "tests/low/low_test.cpp": '#include "divcam/low/low.hpp"\n#include "divcam/side/side.hpp"\n',
    # mid's private header, beside its sources, included by its path under src/mid/.
    "src/mid/part/inner.hpp": "#pragma once\n",
    "src/mid/part/inner.cpp": '#include "part/inner.hpp"\n',
    "src/mid/outer.cpp": '#include "part/inner.hpp"\n',
    "tests/mid/CMakeLists.txt": "divcam_tests(mid)\n",
    "tests/mid/inner_test.cpp": '#include "part/inner.hpp"\n#include "helper.hpp"\n',
    "tests/mid/helper.hpp": "#pragma once\n",
}


class CheckIncludes(unittest.TestCase):
    def problems(self, extra):
        with tree({**LAYERS, **extra}) as root:
            return check_includes.check(root)

    def test_declared_direct_transitive_private_and_test_dependencies_pass(self):
        self.assertEqual(self.problems({}), [])

    def test_a_wrong_way_include_fails_naming_the_file_and_line(self):
        problems = self.problems({"include/divcam/low/low.hpp": '#pragma once\n\n#include "divcam/top/top.hpp"\n'})
        self.assertEqual(len(problems), 1)
        self.assertTrue(problems[0].startswith("include/divcam/low/low.hpp:3: includes divcam/top/"), problems[0])

    def test_a_private_dependency_is_not_visible_in_public_headers_or_to_dependants(self):
        problems = self.problems({
            "include/divcam/mid/mid.hpp": '#pragma once\n#include "divcam/side/side.hpp"\n',
            "src/top/top.cpp": '#include "divcam/side/side.hpp"\n',
        })
        self.assertEqual(sorted(p.split(":")[0] for p in problems), ["include/divcam/mid/mid.hpp", "src/top/top.cpp"])

    def test_a_test_sees_only_what_its_subsystem_and_its_deps_reach(self):
        problems = self.problems({"tests/low/low_test.cpp": '#include "divcam/mid/mid.hpp"\n'})
        self.assertEqual(len(problems), 1)
        self.assertIn("tests/low/low_test.cpp:1", problems[0])

    def test_a_private_header_reached_from_another_subsystem_fails(self):
        problems = self.problems({
            "src/top/top.cpp": '#include "../mid/part/inner.hpp"\n',
            "tests/low/low_test.cpp": '#include "../../src/mid/part/inner.hpp"\n',
        })
        self.assertEqual(sorted(p.split(":")[0] for p in problems), ["src/top/top.cpp", "tests/low/low_test.cpp"])
        self.assertIn("a private header of mid", problems[0])

    def test_a_public_header_including_a_private_one_fails(self):
        problems = self.problems({"include/divcam/mid/mid.hpp": '#pragma once\n#include "part/inner.hpp"\n'})
        self.assertEqual(len(problems), 1)
        self.assertTrue(problems[0].startswith("include/divcam/mid/mid.hpp:2: a public header includes"), problems[0])

    def test_a_cycle_of_deps_is_an_error(self):
        with self.assertRaises(SystemExit):
            self.problems({"src/low/CMakeLists.txt": "divcam_subsystem(low DEPS divcam_top)\n"})

    def test_the_repository_follows_its_declared_dependencies(self):
        self.assertEqual(check_includes.check(ROOT), [])


if __name__ == "__main__":
    unittest.main()
