"""The docs' tables and files of computed numbers against what the code computes now: text equal, numbers
equal within the tolerance the doc states, never digit for digit (the last digits of a floating-point
computation may differ between machines with the same numpy and scipy)."""
import re

NUMBER = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?")
STATED = re.compile(r"(\d+(?:\.\d+)?) %")


def tables_block(text, script):
    """The text between `<!-- tables: <script> --tables -->` and `<!-- end of tables -->`."""
    (block,) = re.findall(rf"<!-- tables: {re.escape(script)} --tables -->\n(.*?)<!-- end of tables -->", text, re.S)
    return block


def stated_tolerance(text):
    """The relative tolerance (a fraction) stated as "N %", the one percentage of the paragraph after the tables."""
    after = text.split("<!-- end of tables -->", 1)[1].strip().split("\n\n", 1)[0]
    (percent,) = STATED.findall(after)
    return float(percent) / 100


def _unit(cell):
    """One unit of the last digit printed: 0.001 for 0.235, 1 for 64."""
    mantissa = cell.lower().split("e")[0]
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    exponent = int(cell.lower().split("e")[1]) if "e" in cell.lower() else 0
    return 10.0 ** (exponent - decimals)


def _is_number(cell):
    return NUMBER.fullmatch(cell) is not None


def _cells(line):
    return [c.strip() for c in line.strip().strip("|").split("|")] if line.lstrip().startswith("|") else None


def table_differences(shown, computed, relative_of=lambda row: 0.0):
    """The lines where two blocks of markdown (tables and prose) differ beyond the tolerance: a number of the
    `shown` block may differ from the `computed` one by one unit of its last digit, or by relative_of(row)
    (row: the shown row's cells) times its value if that is larger; everything else must be equal."""
    out = []
    shown_lines, computed_lines = shown.splitlines(), computed.splitlines()
    if len(shown_lines) != len(computed_lines):
        out.append(f"{len(shown_lines)} lines shown, {len(computed_lines)} computed")
    for number, (a, b) in enumerate(zip(shown_lines, computed_lines), 1):
        row_a, row_b = _cells(a), _cells(b)
        if row_a is None or row_b is None or len(row_a) != len(row_b):
            if a != b:
                out.append(f"line {number}: shown {a!r}, computed {b!r}")
            continue
        rel = relative_of(row_a)
        for x, y in zip(row_a, row_b):
            if _is_number(x) and _is_number(y):
                allowed = max(_unit(x), rel * abs(float(x)))
                if abs(float(x) - float(y)) > allowed * (1 + 1e-9):
                    out.append(f"line {number}: shown {x}, computed {y} (allowed +-{allowed:.3g}): {a}")
            elif x != y:
                out.append(f"line {number}: shown {x!r}, computed {y!r}: {a}")
    return out


def number_differences(shown, computed, abs_tol):
    """Where two texts of numbers (a gait file) differ: every token equal, numbers within abs_tol."""
    split = re.compile(r"([\s,=\[\]]+)")
    a, b = split.split(shown), split.split(computed)
    if len(a) != len(b):
        return [f"{len(a)} tokens shown, {len(b)} computed"]
    return [f"token {i}: shown {x!r}, computed {y!r}" for i, (x, y) in enumerate(zip(a, b))
            if x != y and not (_is_number(x) and _is_number(y) and abs(float(x) - float(y)) <= abs_tol)]
