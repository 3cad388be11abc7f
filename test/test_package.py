"""package.xml as rosdep and catkin_pkg read it, and the LICENSE that matches it."""

import pathlib
import re
import xml.etree.ElementTree as ET

ROOT = pathlib.Path(__file__).resolve().parent.parent
# catkin_pkg's test of a maintainer email (an address like a@b.c makes it reject package.xml)
EMAIL = re.compile(r"^[-a-zA-Z0-9_%+]+(\.[-a-zA-Z0-9_%+]+)*@[-a-zA-Z0-9%]+"
                   r"(\.[-a-zA-Z0-9%]+)*\.[a-zA-Z]{2,}$")


def test_package_xml_declares_what_the_code_and_tests_use():
    """package.xml: the yourdfpy rosdep key, the message packages the node imports, PyYAML for
    the tests, a maintainer with a valid email, and an Apache-2.0 LICENSE file with the full
    text."""
    root = ET.parse(ROOT / "package.xml").getroot()
    exec_deps = {e.text for e in root.iter("exec_depend")}
    test_deps = {e.text for e in root.iter("test_depend")}
    assert {"python3-yourdfpy-pip", "trajectory_msgs", "std_srvs", "diagnostic_msgs",
            "rclpy"} <= exec_deps
    assert {"python3-yaml", "python3-pytest", "python3-hypothesis"} <= test_deps
    maintainer = root.find("maintainer")
    assert maintainer.text.strip() and EMAIL.match(maintainer.get("email"))
    assert not maintainer.get("email").endswith("example.com")
    assert root.find("license").text == "Apache-2.0"
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert "Apache License" in text and "Version 2.0, January 2004" in text
    assert "END OF TERMS AND CONDITIONS" in text and len(text) > 10000
