"""A lab's own Turtle files compiled with OntoThor (RECOVER_ONTOLOGY_PATH), without touching the repo."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from pydantic import ValidationError

from recover.compiler import (
    OntologyError,
    compile_text,
    ensure_compiled,
    extra_output_path,
    extra_source_files,
    is_stale,
    main,
    source_digest,
    source_files,
)
from recover.settings import Settings

REPO = Path(__file__).resolve().parents[1]
TTL_DIR = REPO / "ontology_ttl"
GENERATED = REPO / "prolog" / "generated" / "ontothor.pl"

LAB = """\
@prefix ot:   <http://recover.dev/ontothor#> .
@prefix owl:  <http://www.w3.org/2002/07/owl#> .
@prefix rdfs: <http://www.w3.org/2000/01/rdf-schema#> .
ot:Thermos a owl:Class ; rdfs:subClassOf ot:Container ; ot:hasProperty ot:Fillable ;
    rdfs:comment "A lab's vacuum flask." .
"""


@pytest.fixture
def lab(tmp_path: Path) -> Path:
    d = tmp_path / "lab"
    d.mkdir()
    (d / "thermos.ttl").write_text(LAB, encoding="utf-8")
    return d


def test_extra_paths_expand_directories_and_keep_order(tmp_path: Path, lab: Path) -> None:
    other = tmp_path / "other.turtle"
    other.write_text(LAB.replace("Thermos", "Flask"), encoding="utf-8")
    files = extra_source_files(f"{other}{os.pathsep}{lab}{os.pathsep}{other}")
    assert files == [other.resolve(), (lab / "thermos.ttl").resolve()]
    assert extra_source_files(None) == [] and extra_source_files("") == []


def test_a_missing_extra_path_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(OntologyError, match="does not exist"):
        extra_source_files(str(tmp_path / "nope.ttl"))
    (tmp_path / "empty").mkdir()
    with pytest.raises(OntologyError, match=r"no \*.ttl"):
        extra_source_files(str(tmp_path / "empty"))


def test_the_extra_classes_are_compiled_with_ontothor(lab: Path) -> None:
    extra = extra_source_files(str(lab))
    compiled = compile_text(TTL_DIR, extra)
    assert "ot('Thermos', subClassOf, 'Container')." in compiled.text
    assert "ot('Mug', type, 'owl:Class')." in compiled.text
    assert compiled.digest == source_digest([*source_files(TTL_DIR), *extra])
    assert compiled.digest != compile_text(TTL_DIR).digest


def test_a_bad_lab_file_is_validated_like_the_shipped_ones(tmp_path: Path) -> None:
    bad = tmp_path / "bad.ttl"
    bad.write_text(LAB.replace("ot:Container", "ot:Containr"), encoding="utf-8")
    with pytest.raises(OntologyError, match="ot:Containr is used but never declared"):
        compile_text(TTL_DIR, [bad])


def test_output_is_per_configuration_and_staleness_covers_the_lab_files(
        tmp_path: Path, lab: Path) -> None:
    extra = extra_source_files(str(lab))
    out = extra_output_path(extra, tmp_path / "cache")
    assert out.name == "ontothor.pl" and (tmp_path / "cache") in out.parents
    assert out != extra_output_path(extra_source_files(str(lab / "thermos.ttl")) + [GENERATED],
                                    tmp_path / "cache")
    before = GENERATED.read_bytes()
    assert ensure_compiled(TTL_DIR, out, extra) is True
    assert not is_stale(TTL_DIR, out, extra)
    assert is_stale(TTL_DIR, out), "the same file is stale for a configuration without the lab"
    (lab / "thermos.ttl").write_text(LAB.replace("vacuum flask", "steel flask"), encoding="utf-8")
    assert is_stale(TTL_DIR, out, extra), "editing a lab file must make the output stale"
    assert ensure_compiled(TTL_DIR, out, extra) is True
    assert GENERATED.read_bytes() == before, "the repository's compiled file is never touched"


def test_the_cli_refuses_to_write_a_lab_into_the_repository(lab: Path, tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(REPO)
    assert main(["--extra", str(lab)]) == 1
    out = tmp_path / "o" / "ontothor.pl"
    assert main(["--extra", str(lab), "--out", str(out)]) == 0
    assert "Thermos" in out.read_text(encoding="utf-8")


def test_settings_read_the_ontology_path(lab: Path, tmp_path: Path) -> None:
    s = Settings(db=":memory:", ontology_path=f"{lab}{os.pathsep}")
    assert s.ontology_paths == (lab,)
    assert Settings(db=":memory:", ontology_path=" ").ontology_paths == ()
    with pytest.raises(ValidationError, match="do not exist"):
        Settings(db=":memory:", ontology_path=str(tmp_path / "missing.ttl"))
