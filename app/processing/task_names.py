"""Names of the Celery tasks and queues, the one definition shared by the publisher (app) and the worker."""

from app.processing.tables import PROCESS_FLIGHT, RECOMPUTE_FATIGUE, UNCERTAINTY_BAND

PROCESS_FLIGHT_TASK = "gearlife.process_flight"
RECOMPUTE_FATIGUE_TASK = "gearlife.recompute_fatigue"
UNCERTAINTY_BAND_TASK = "gearlife.uncertainty_band"

#: the queue of the pipeline's primary path (processing and recomputes)
PRIMARY_QUEUE = "gearlife"
#: the low-priority queue of the Monte Carlo bands: its own (niced) worker, so the primary path never waits
BAND_QUEUE = "gearlife-bands"

#: task that runs each job kind (the app publishes and the re-dispatch sweep re-sends by kind)
TASK_BY_KIND = {
    PROCESS_FLIGHT: PROCESS_FLIGHT_TASK,
    RECOMPUTE_FATIGUE: RECOMPUTE_FATIGUE_TASK,
    UNCERTAINTY_BAND: UNCERTAINTY_BAND_TASK,
}
