"""Named readings of the quasi-LPV design (issue 23, A-QLPV-16..18): names and paths
(:mod:`.readings`), the bound rule (:mod:`.bound`), the table and report (:mod:`.table`)."""
