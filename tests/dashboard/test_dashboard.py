"""The dashboard in a real headless Chromium (Debian's ``chromium``, driven by Playwright) against a live
server whose flights were processed by a real worker: every page loads with data, its plots render, the
browser logs no error, and a screenshot of each page is written to ``var/screenshots/`` (gitignored)."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from tests.e2e.conftest import dispatch_to_test_broker, start_worker  # noqa: F401  (fixtures)
from tests.e2e.helpers import MAIN_GEAR, aircraft_with_main_gears, upload, wait_for_flight
from tests.live_server import live_server

ROOT = Path(__file__).resolve().parents[2]
SCREENSHOTS = ROOT / "var" / "screenshots"
CHROMIUM = Path("/usr/bin/chromium")
CHROMIUM_FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]
PROCESS_TIMEOUT_S = 180.0


@pytest.fixture(scope="module")
def synth_files(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    """Two simulated touchdowns of one aircraft (models.synth), made once for this module."""
    from models.synth import generate_dataset

    out = tmp_path_factory.mktemp("dashboard-synth")
    manifest = generate_dataset(out, 2, seed=23, rate=50.0, noise="white", tails=("D-AGLA",))
    return [out / e["files"]["qar_hdf5"]["name"] for e in manifest["flights"]]


@pytest.fixture
def processed_fleet(client, tenant, start_worker, synth_files, reconfigure) -> dict:  # noqa: F811
    """Aircraft D-AGLA with both main-gear struts installed, its flights uploaded and processed by a worker,
    with Monte Carlo bands of 3 samples."""
    reconfigure(uncertainty_samples=3)
    # MLG-L inducted used: its cycles before monitoring are charged an imputed damage
    ids: dict = aircraft_with_main_gears(client, tenant, cycles_at_induction={"MLG-L": 5000})
    ids["flights"] = [upload(client, tenant, ids["aircraft"], path).json()["flight_id"] for path in synth_files]
    worker = start_worker()
    for flight_id in ids["flights"]:
        flight = wait_for_flight(client, tenant, flight_id, timeout=PROCESS_TIMEOUT_S)
        assert flight["status"] == "processed", (flight["error"], worker.output()[-3000:])
    deadline = time.monotonic() + PROCESS_TIMEOUT_S
    for position in MAIN_GEAR:  # the band jobs follow on their own queue
        while True:
            fatigue = client.get(f"/v1/components/{ids[position]}/fatigue", headers=tenant.headers).json()["fatigue"]
            if fatigue["band"] is not None and fatigue["band"]["coverage"] == 1.0:
                break
            assert time.monotonic() < deadline, worker.output()[-3000:]
            time.sleep(0.2)
    return ids


@pytest.fixture
def page(tmp_path) -> Iterator:
    """A page of a fresh Chromium profile; collects console errors and uncaught exceptions."""
    from playwright.sync_api import sync_playwright

    assert CHROMIUM.exists(), "Debian's chromium is needed (./dev test installs it: apt-get install chromium)"
    with sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            str(tmp_path / "chromium-profile"),
            executable_path=str(CHROMIUM),
            args=CHROMIUM_FLAGS,
            headless=True,
            viewport={"width": 1400, "height": 1000},
        )
        page = context.new_page()
        page.errors = []
        page.on("console", lambda m: m.type == "error" and page.errors.append(f"console: {m.text}"))
        page.on("pageerror", lambda e: page.errors.append(f"page error: {e}"))
        yield page
        context.close()


def screenshot(page, name: str) -> Path:
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    path = SCREENSHOTS / f"{name}.png"
    page.screenshot(path=str(path), full_page=True)
    print(f"screenshot: {path}")
    return path


def drawn_plots(page) -> list[dict]:
    """Each uPlot on the page: its title and how many canvas pixels are not blank."""
    return page.evaluate(
        """() => [...document.querySelectorAll('.plot')].map((box) => {
            const canvas = box.querySelector('canvas');
            const pixels = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
            let ink = 0;
            for (let i = 3; i < pixels.length; i += 4) if (pixels[i] > 0) ink++;
            return { title: box.dataset.plot, ink, series: box.querySelectorAll('.u-legend .u-series').length };
        })"""
    )


def test_fleet_gear_and_flight_pages_show_the_processed_data(client, tenant, processed_fleet, page) -> None:
    with live_server() as base:
        page.goto(f"{base}/dashboard")
        page.wait_for_selector("#login:not([hidden])")
        page.fill("#api-key", "gl_wrong_key")
        page.click("#login-form button")
        page.wait_for_selector("#login-error:has-text('refused')")
        page.errors.clear()  # the refused key's 401 is the one error expected here

        page.fill("#api-key", tenant.key)
        page.click("#login-form button")
        page.wait_for_selector("body[data-view=fleet]")
        rows = page.locator("#fleet-table tbody tr")
        assert rows.count() == 3  # NLG (nothing fitted), MLG-L, MLG-R
        fleet = client.get("/v1/fleet/gears", headers=tenant.headers).json()["items"]
        for gear in fleet:
            row = page.locator(f"#fleet-table tbody tr:has(td:text-is('{gear['position']}'))")
            fatigue = gear["fatigue"]
            if gear["position"] in MAIN_GEAR:  # both main gears have counted both landings
                assert row.get_attribute("data-status") in ("ok", "due", "exceeded")
                assert float(row.locator("td[data-key=fi]").get_attribute("data-value")) == fatigue["fatigue_index"] > 0
                shown = float(row.locator("td[data-key=rfc]").get_attribute("data-value"))
                assert shown == fatigue["remaining_flight_cycles"]
                assert row.locator("td[data-key=coverage]").inner_text() == str(len(processed_fleet["flights"]))
                assert row.locator("td").nth(8).inner_text() == str(gear["hard_landings"])
                assert "P5–P95" in row.locator("td[data-key=fi]").inner_text()  # the band beside the FI
            else:
                assert row.get_attribute("data-status") == "none" and "(not fitted)" in row.inner_text()
        screenshot(page, "fleet")

        page.fill("#fleet-filter", "SN-MLG-R")
        assert rows.count() == 1
        page.fill("#fleet-filter", "")
        page.fill("#due-fi", "0.0000001")  # every gear with damage is now coming due
        page.press("#due-fi", "Tab")  # leaving the field commits the threshold
        assert page.locator("#fleet-table tbody tr[data-status=due]").count() == 2
        page.click("#fleet-table th[data-key=serial_number]")
        serials = page.locator("#fleet-table tbody tr td:nth-child(4)").all_inner_texts()
        assert serials[:2] == ["SN-MLG-L", "SN-MLG-R"]

        page.click(f"#fleet-table tbody tr[data-component='{processed_fleet['MLG-L']}']")
        page.wait_for_selector("body[data-view=gear]")
        plots = drawn_plots(page)
        assert [p["title"].split(" (")[0] for p in plots] == [
            "FI against flight cycles",
            "FI against time",
            "Damage per flight",
        ]
        assert all(p["ink"] > 500 for p in plots), plots
        assert page.locator("#log-card tbody tr").count() == 1
        assert page.locator("#history-table tbody tr").count() == len(processed_fleet["flights"])
        served = client.get(f"/v1/components/{processed_fleet['MLG-L']}/fatigue", headers=tenant.headers).json()
        assert served["fatigue"]["governing_hot_spot"] in page.inner_text("#card-hot-spot")
        coverage = served["fatigue"]["coverage"]
        assert coverage["cycles_before_monitoring"] == 5000
        assert coverage["fatigue_index_with_imputed"] > served["fatigue"]["fatigue_index"]
        assert page.locator("#card-fi-imputed").count() == 1
        band = served["fatigue"]["band"]
        assert f"{band['landings_covered']} / {band['landings_counted']} landings" in page.inner_text("body")
        assert page.locator("#card-fi-band").count() == 1
        whole_life = band["fatigue_index_with_imputed"]  # the band over the whole life, imputed damage added
        assert whole_life["p5"] > band["fatigue_index"]["p5"]
        assert page.locator("#card-fi-imputed-band").count() == 1
        assert "5,000 before monitoring" in page.inner_text("body[data-view=gear]")
        screenshot(page, "gear")

        page.click("#history-table tbody tr:first-child a")
        page.wait_for_selector("body[data-view=flight]")
        plots = drawn_plots(page)
        assert [p["title"] for p in plots] == [f"{g}: observed axle loads" for g in MAIN_GEAR]
        assert all(p["ink"] > 500 and p["series"] >= 4 for p in plots), plots  # x plus Fx, Fy, Fz
        assert "missing_optional_channels" in page.inner_text("#quality")
        assert page.locator("td .band").count() >= 2 * 4  # per gear: Fx, Fy, Fz peak and damage bands
        screenshot(page, "flight")
    assert page.errors == []


def test_landing_loads_endpoint_serves_the_observer_series(client, tenant, processed_fleet, synth_files) -> None:
    """What the flight view plots is the observer's output for that file, sample for sample, on its time base."""
    from models.flight_data import read_flight_file
    from models.observer import load_aircraft_definition, observe

    flight_id, path = processed_fleet["flights"][0], synth_files[0]
    served = client.get(f"/v1/flights/{flight_id}/landings/0/loads", headers=tenant.headers).raise_for_status().json()
    offline = observe(read_flight_file(path), load_aircraft_definition()).landings[0]
    assert [g["position"] for g in served["gears"]] == list(MAIN_GEAR)
    for gear in served["gears"]:
        truth = offline.gears[gear["position"]]
        np.testing.assert_allclose(gear["time_s"], truth.time, rtol=0, atol=1e-9)
        for k, name in enumerate(("Fx", "Fy", "Fz", "Mx", "My", "Mz")):
            np.testing.assert_array_equal(gear[name], truth.axle_load[:, k])
    missing = client.get(f"/v1/flights/{flight_id}/landings/5/loads", headers=tenant.headers)
    assert missing.status_code == 404 and missing.headers["content-type"] == "application/problem+json"
