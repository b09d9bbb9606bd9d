"""Reports written from a finished results/ tree: the result pages under docs/results/
(`pages`), stamped with the commit and the date, never copied by hand."""
