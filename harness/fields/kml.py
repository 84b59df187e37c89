"""KML and KMZ (zipped KML) through fastkml: every Placemark's Polygon or MultiGeometry, named by <name>.

KML's outerBoundaryIs/innerBoundaryIs become exterior and holes; fastkml gives them as pygeoif shapes
whose `__geo_interface__` is GeoJSON, so the rest is the GeoJSON path. Placemarks come in fastkml's order,
which puts a container's sub-folders before its own placemarks; regions are known by name, not position."""

from __future__ import annotations

import zipfile
from pathlib import Path

from fastkml import Placemark, kml

from harness.fields.polygon import FieldPolygon, polygons_from_geometry
from planner.errors import InputError


def _kml_text(path: Path) -> bytes:
    if path.suffix.lower() != ".kmz":
        return path.read_bytes()
    try:
        with zipfile.ZipFile(path) as z:
            names = [n for n in z.namelist() if n.lower().endswith(".kml")]
            if not names:
                raise InputError(f"{path} (KMZ): the archive holds no .kml file")
            # Google Earth writes doc.kml; otherwise the first KML at the archive's top level is the document.
            main = "doc.kml" if "doc.kml" in names else min(names, key=lambda n: (n.count("/"), n))
            return z.read(main)
    except zipfile.BadZipFile:
        raise InputError(f"{path} (KMZ): not a zip archive") from None


def _placemarks(feature) -> list[Placemark]:
    if isinstance(feature, Placemark):
        return [feature]
    return [p for child in getattr(feature, "features", None) or [] for p in _placemarks(child)]


def read_kml(path: Path) -> list[FieldPolygon]:
    where = f"{path} ({'KMZ' if path.suffix.lower() == '.kmz' else 'KML'})"
    text = _kml_text(path)
    try:
        doc = kml.KML.from_string(text)
    except Exception as exc:  # fastkml/lxml raise many types for a broken document
        raise InputError(f"{where}: not a readable KML document ({type(exc).__name__}: {exc})") from None
    placemarks = _placemarks(doc)
    out: list[FieldPolygon] = []
    for k, pm in enumerate(placemarks):
        default = f"{path.stem} {k + 1}" if len(placemarks) > 1 else path.stem
        name = (pm.name or "").strip() or default
        if pm.geometry is None:
            raise InputError(f"{where}: placemark '{name}' has no geometry")
        out += polygons_from_geometry(pm.geometry.__geo_interface__, name, where)
    return out
