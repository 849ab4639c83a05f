#!/usr/bin/env python3
"""CTest fixture cli_base: builds WORK/fixture (see jfcli.build_fixture)."""
import jfcli

jf, work, _ = jfcli.main_args()
print("fixture:", jfcli.build_fixture(jf, work, force=True))
