"""The README's library example runs as written and gives a finite, positive answer."""

from __future__ import annotations

import math
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_library_example_runs():
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert blocks, "README has no python example"
    namespace: dict = {}
    exec(compile(blocks[0], str(README), "exec"), namespace)
    result = namespace["result"]
    assert 0 < result.gear_damage < 1
    assert result.remaining.fatigue_index == 3 * result.gear_damage  # SF 3 by default
    assert math.isfinite(result.remaining.remaining_flight_cycles) and result.remaining.remaining_flight_cycles > 0


def test_readme_configuration_table_names_every_setting_with_its_default():
    """Every ``Settings`` field is in the README's configuration table, every variable there is a field, and the
    literal defaults the table states (numbers, words) are the fields' defaults."""
    from app.config import Settings

    text = README.read_text()
    table = text[text.index("| variable | default | meaning |") : text.index("## Command line")]
    fields = Settings.model_fields
    named: set[str] = set()
    for line in (line for line in table.splitlines()[2:] if line.startswith("|")):
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        names = re.findall(r"`GEARLIFE_(\w+)`", cells[0])
        defaults = re.findall(r"`([^`]*)`", cells[1])
        for index, name in enumerate(name.lower() for name in names):
            assert name in fields, f"GEARLIFE_{name.upper()} is not a setting"
            named.add(name)
            stated = defaults[index] if index < len(defaults) else None
            default = fields[name].default
            if stated is not None and isinstance(default, int | float | str) and re.fullmatch(r"[\w.\-]+", stated):
                assert str(default) == stated or default == float(stated), (name, default, stated)
    assert named == set(fields) - {"dashboard_coming_due_fatigue_index", "dashboard_coming_due_remaining_cycles"}
    assert all(f"GEARLIFE_{name.upper()}" in text for name in fields)  # those two: in the Dashboard section
