"""Known-pose scenes for the vision tests: the renderer's marker texture seen by the thesis camera."""
from __future__ import annotations

import cv2
import numpy as np

from aerohook.vision import dictionaries, render


def random_view(rng: np.random.Generator, r_range=(0.5, 3.0), tilt_deg=(0.0, 60.0), offset=0.05):
    """(rvec, tvec) of a marker at the origin of its frame seen from a random camera: distance in
    ``r_range``, angle off the marker normal in ``tilt_deg``, any roll, aimed near the marker."""
    dist = rng.uniform(*r_range)
    tilt = np.radians(rng.uniform(*tilt_deg))
    az = rng.uniform(0.0, 2 * np.pi)
    eye = dist * np.array([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)])
    target = np.r_[rng.normal(0.0, offset, 2), 0.0]
    rv, tv = render.look_at(eye, target, up=(0.0, 1.0, 0.0))
    return render.compose([0.0, 0.0, rng.uniform(-np.pi, np.pi)], [0.0, 0.0, 0.0], rv, tv)


def marker_frame(cam, rvec, tvec, marker_id=7, size=0.10, dict_name="DICT_4X4_50", rng=None, noise=2.0, ss=2):
    d = dictionaries.get(dict_name)
    return render.render(cam, [render.marker_plane(d, marker_id, size, rvec, tvec)], ss=ss, noise_sigma=noise,
                         rng=rng)


def att_err_deg(rvec_a, rvec_b) -> float:
    Ra, _ = cv2.Rodrigues(np.asarray(rvec_a, float))
    Rb, _ = cv2.Rodrigues(np.asarray(rvec_b, float))
    c = (np.trace(Ra.T @ Rb) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def map_toml(markers: list[dict], size: float, dictionary: str = "DICT_4X4_50") -> str:
    """A marker map file's text: ``markers`` as {"id", "position", optional "q", "size", "pallet"}."""
    lines = [f'dictionary = "{dictionary}"', f"size = {size!r}"]
    for m in markers:
        lines += ["[[marker]]", f"id = {m['id']}"]
        for key in ("size", "pallet", "position", "q"):
            if key in m:
                v = m[key]
                lines.append(f"{key} = " + ("true" if v is True else "false" if v is False else
                                            f"[{', '.join(repr(float(x)) for x in v)}]" if isinstance(v, (list, tuple))
                                            else repr(v)))
    return "\n".join(lines) + "\n"
