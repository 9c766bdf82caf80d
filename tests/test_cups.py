"""Cup model, catalogue files and the choice of a cup."""

import math

import pytest

from polypus.cups import (Catalogue, CatalogueError, Cup, effective_diameter_m, holding_force_N,
                          load_catalogue, parse_catalogue_toml, select_cup)


@pytest.fixture(scope="module")
def builtin():
    return load_catalogue()


def test_builtin_vasb_figures_and_derived_diameters(builtin):
    # Paper Sec. 4: 34 N (30 mm) and 56 N (40 mm) at -70 kPa; d_eff = sqrt(4 F / (pi |dp|)).
    c30, c40 = builtin.get("festo-vasb-30"), builtin.get("festo-vasb-40")
    assert c30.capacity_N(-70) == pytest.approx(34.0, rel=1e-12)
    assert c40.capacity_N(-70) == pytest.approx(56.0, rel=1e-12)
    assert c30.effective_diameter_m * 1e3 == pytest.approx(24.87, abs=0.01)
    assert c40.effective_diameter_m * 1e3 == pytest.approx(31.92, abs=0.01)
    assert c30.effective_diameter_m < c30.nominal_diameter_m
    for cup in builtin.cups:
        assert "Sec. 4" in cup.source and cup.derived  # every number has its source


def test_capacity_scales_with_vacuum_magnitude(builtin):
    cup = builtin.get("festo-vasb-40")
    assert cup.capacity_N(-35) == pytest.approx(28.0, rel=1e-12)
    assert holding_force_N(0.02, -50e3) == pytest.approx(50e3 * math.pi * 1e-4, rel=1e-12)
    assert effective_diameter_m(holding_force_N(0.0123, -60e3), -60e3) == pytest.approx(0.0123, rel=1e-12)


@pytest.mark.parametrize("peak, safety, expected", [
    (42.74, 1.0, "festo-vasb-40"),
    (42.74, 2.0, None),
    (18.54, 1.0, "festo-vasb-30"),
    (17.0, 2.0, "festo-vasb-30"),   # exactly at the limit: 34 / 2 = 17
    (17.01, 2.0, "festo-vasb-40"),
    (math.inf, 1.0, None),          # a grasp that cannot hold
])
def test_select_smallest_sufficient_cup(builtin, peak, safety, expected):
    sel = select_cup(builtin, peak, -70.0, safety)
    assert (None if sel.cup is None else sel.cup.name) == expected
    if expected is not None:
        assert sel.margin_N == pytest.approx(sel.capacity_N / safety - peak)
        assert sel.margin_N >= 0
    else:
        assert sel.capacity_N is None and sel.margin_N is None


def test_deeper_vacuum_can_make_the_small_cup_enough(builtin):
    assert select_cup(builtin, 42.74, -70.0, 1.0).cup.name == "festo-vasb-40"
    assert select_cup(builtin, 42.74, -90.0, 1.0).cup.name == "festo-vasb-30"  # 34 * 90/70 = 43.7 N


@pytest.mark.parametrize("kwargs, match", [
    (dict(safety_factor=0.99), "safety factor must be >= 1"),
    (dict(safety_factor=math.nan), "safety factor"),
    (dict(vacuum_kPa=5.0), "vacuum_kPa must be a gauge vacuum"),
    (dict(vacuum_kPa=-120.0), "vacuum_kPa must be a gauge vacuum"),
])
def test_select_rejects_bad_inputs(builtin, kwargs, match):
    with pytest.raises(CatalogueError, match=match):
        select_cup(builtin, 10.0, **kwargs)


def test_unknown_cup_names_the_known_ones(builtin):
    with pytest.raises(CatalogueError, match="known cups: festo-vasb-30, festo-vasb-40"):
        builtin.get("vasb-50")


def test_user_toml_and_csv_catalogues(tmp_path):
    toml = tmp_path / "mine.toml"
    toml.write_text('[catalogue]\nname = "mine"\n'
                    '[[cup]]\nname = "big"\neffective_diameter_mm = 50\nsource = "my test bench, 2024"\n'
                    '[[cup]]\nname = "small"\nrated_force_N = 10\nrated_vacuum_kPa = -60\nsource = "datasheet X"\n')
    cat = load_catalogue(toml)
    assert cat.names == ["small", "big"]  # sorted by size
    assert cat.get("small").capacity_N(-60) == pytest.approx(10.0)
    assert cat.get("big").capacity_N(-80) == pytest.approx(80e3 * math.pi * 0.05**2 / 4)
    csv = tmp_path / "mine.csv"
    csv.write_text("name,effective_diameter_mm,rated_force_N,rated_vacuum_kPa,source\n"
                   "a,20,,,bench\n"
                   "b,,30,-70,vendor table\n")
    cat = load_catalogue(csv)
    assert cat.get("b").capacity_N(-70) == pytest.approx(30.0)
    assert cat.get("a").effective_diameter_m == pytest.approx(0.020)


@pytest.mark.parametrize("body, match", [
    ('[[cup]]\nname = "x"\neffective_diameter_mm = 20\n', "source"),
    ('[[cup]]\nname = "x"\neffective_diameter_mm = 20\nrated_force_N = 3\nrated_vacuum_kPa = -70\nsource = "s"\n',
     "either effective_diameter_mm"),
    ('[[cup]]\nname = "x"\nrated_force_N = 3\nsource = "s"\n', "rated_vacuum_kPa"),
    ('[[cup]]\nname = "x"\neffective_diameter_mm = 20\nsource = "s"\ndiamter_mm = 3\n', "unknown key"),
    ('[[cup]]\nname = "x"\neffective_diameter_mm = -2\nsource = "s"\n', "effective_diameter_mm"),
    ('[[cup]]\nname = "x"\neffective_diameter_mm = 2\nsource = "s"\n'
     '[[cup]]\nname = "x"\neffective_diameter_mm = 3\nsource = "s"\n', "unique"),
    ('[catalogue]\nname = "empty"\n', "lists no cup"),
    ('cups = 3\n', "unknown top-level key"),
])
def test_bad_catalogues_name_the_field(body, match):
    with pytest.raises(CatalogueError, match=match):
        parse_catalogue_toml(body, "test.toml")


def test_bad_catalogue_path(tmp_path):
    with pytest.raises(CatalogueError, match="cannot read"):
        load_catalogue(tmp_path / "missing.toml")
    with pytest.raises(CatalogueError, match=".toml or .csv"):
        load_catalogue(tmp_path / "cups.json")


def test_catalogue_object_sorts_by_diameter():
    cat = Catalogue((Cup("b", 0.03, "s"), Cup("a", 0.02, "s")))
    assert cat.names == ["a", "b"]
