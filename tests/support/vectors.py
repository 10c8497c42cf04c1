"""Reader of the golden vector files in protocol/vectors/ (format in protocol/vectors/README.md)."""
from pathlib import Path

VECTOR_DIR = Path(__file__).resolve().parents[2] / "protocol" / "vectors"


def records(name, kind=None):
    """[(kind, {key: value})] of a .vec file, comments skipped; only `kind` records if given."""
    out = []
    for line in (VECTOR_DIR / name).read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        head, *pairs = line.split()
        fields = dict(p.split("=", 1) for p in pairs)
        if kind is None or head == kind:
            out.append((head, fields))
    return out
