"""Batch: designs and parts for many patients as tasks on ``dask.distributed`` (``run``; docs/batch.md); the
printed parts as the optimiser's constraint (``parts_check``; docs/optimize.md)."""
from .run import (  # noqa: F401
    ALLOWED_FAILURES, COLUMNS, DEFAULT_PERCENTILES, DEFAULT_RETRIES, INDEX_FIELDS, LOCAL_CLUSTER_CONFIG, MAX_ROWS,
    PEAK_TENSION_GRID_N, SAFE_ID, SCHEDULER_ADDRESS_RE, BadRow, Row, check_patient_id, dashboard_link, failed_entry,
    index_entries, open_client, patient_folder,
    population_rows, read_patients, run_batch, run_row, scheduler_address, warm, write_index)
from .parts_check import (  # noqa: F401
    optimize_buildable, optimize_note, parts_buildable, parts_screen, parts_violations, record_of_design, shared_screens,
    size_setting_builds)
