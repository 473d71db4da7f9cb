"""The paper's published figures, for comparison beside ours (never used to tune)."""

from __future__ import annotations

# RMS of xy_e [m] and theta_e [rad] per scenario and controller kind: Tables 4, 5 and 7.
RMS_TABLES: dict[str, tuple[str, dict[str, tuple[float, float]]]] = {
    "ideal": ("Table 4", {"vsc": (0.0358, 0.0725), "afvsc": (0.0382, 0.0828)}),
    "realistic": ("Table 5", {"vsc": (0.1299, 0.1335), "afvsc": (0.1252, 0.0940)}),
    "experimental": ("Table 7", {"afvsc": (0.0892, 0.1176)}),
}


def paper_rms(
    scenario: str, controller_kind: str, trajectory_kind: str
) -> tuple[str, float, float] | None:
    """(table, rms_xy_e, rms_theta_e) the paper reports for this setting, if any."""
    if trajectory_kind != "eight" or scenario not in RMS_TABLES:
        return None
    table, rows = RMS_TABLES[scenario]
    if controller_kind not in rows:
        return None
    xy, th = rows[controller_kind]
    return table, xy, th
