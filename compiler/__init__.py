"""The offline half of rmc: front end, GR(1) IR, passes, printers and the command line."""
