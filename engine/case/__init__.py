"""The case file: one JSON document that fully describes a job, and its conversion to SI values.

Quantities are plain numbers in SI base units or strings with units ("60 kN", "6.5 m/h", "19.5 lb/ft").
Unknown keys, missing required keys, wrong units and out-of-range values raise InputError naming the key.
Defaults exist only for numerics and the tool's own geometry; each default that touches the physics is
reported in `Case.notes`, so nothing changes the answer silently.

`Case.document` is the normalised document (SI numbers, survey stations inline): what is saved, hashed for
caching, and edited by `with_value` (the CLI's --set and the sweeps).

The rooms: `schema` (the keys, their dimensions, defaults and bounds), `document` (the JSON document: read,
hashed, edited by key), `survey` and `study_block` (the two blocks with rules of their own), `parse` (the
`Case` value and `parse_case`, which checks the sections against each other). This package's names below are
its public API.
"""
from engine.case.document import MAX_CASE_BYTES, canonical_json, case_json, set_in_document
from engine.case.parse import Case, Drilling, Hole, Mud, Numerics, load_case, parse_case, save_case
from engine.case.schema import (BIT_DEPTH_BOUNDS, COMPONENT_KEYS, FIXED_TRANSIENT, SCHEMA, SCHEMA_HYDRAULICS,
                                dimension_of, numeric_keys)
from engine.case.study_block import STUDY_KEYS, parse_study
from engine.case.survey import NO_FILES

__all__ = ["BIT_DEPTH_BOUNDS", "COMPONENT_KEYS", "FIXED_TRANSIENT", "MAX_CASE_BYTES", "NO_FILES", "SCHEMA",
           "SCHEMA_HYDRAULICS", "STUDY_KEYS", "Case", "Drilling", "Hole", "Mud", "Numerics", "canonical_json",
           "case_json", "dimension_of", "load_case", "numeric_keys", "parse_case", "parse_study", "save_case",
           "set_in_document"]
