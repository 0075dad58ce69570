"""Markdown files of named sections: a section is replaced in place, others stay byte for byte."""

from ski_ocp.results.sections import read_section, replace_sections, section_names, update_sections


def test_replacing_a_section_keeps_every_byte_outside_it():
    text = ("# title\n\nintro\n<!-- bench:a -->\nold a\n<!-- /bench:a -->\nmiddle\n"
            "<!-- bench:b -->\nb body\n<!-- /bench:b -->\ntail\n")
    new = replace_sections(text, {"a": "new a\nline 2"})
    assert read_section(new, "a") == "new a\nline 2"
    assert new.replace("new a\nline 2", "old a") == text


def test_a_new_section_is_appended_in_order():
    new = replace_sections("# t\n", {"x": "1", "y": "2"})
    assert section_names(new) == ["x", "y"]
    assert new.startswith("# t\n\n<!-- bench:x -->")


def test_a_file_without_sections_starts_from_the_title(tmp_path):
    p = tmp_path / "B.md"
    p.write_text("# legacy table without markers\n")
    update_sections(p, {"problems": "table"}, "# ski_ocp benchmark\n")
    text = p.read_text()
    assert "legacy" not in text and text.startswith("# ski_ocp benchmark\n")
    update_sections(p, {"scaling": "study"}, "# ski_ocp benchmark\n")
    assert read_section(p.read_text(), "problems") == "table"
    assert read_section(p.read_text(), "scaling") == "study"
