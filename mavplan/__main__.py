from mavplan.cli import entry

entry()
