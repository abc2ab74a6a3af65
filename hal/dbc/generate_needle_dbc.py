#!/usr/bin/python3
"""Rewrites needle_bus.dbc from the one frame table, codegen/can/frame_table.json.

The DBC is generated (banner and inputs hash in its VERSION line); edit the table, not the DBC.
The ctest can_dbc_generated fails when this file is not what the table gives.
Run: /usr/bin/python3 generate_needle_dbc.py
"""
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.join(HERE, "..", "..")
sys.exit(subprocess.call([sys.executable, os.path.join(ROOT, "codegen", "can", "generate_can_layout.py"),
                          os.path.join(ROOT, "codegen", "can", "frame_table.json"),
                          "--dbc", os.path.join(HERE, "needle_bus.dbc")]))
