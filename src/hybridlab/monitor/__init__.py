"""The live browser monitor of a real-time run, and its replay of a result file.

``hybridlab run FILE --realtime --monitor`` serves a page on loopback that shows the run
as it goes (:mod:`hybridlab.monitor.scopes`): the key channels, the tracking error and its
running RMS, the synchronisation subspace plot, the running delay estimate and the FEI,
each limit's margin, the lateness histogram and the overrun counter, the events. A
process beside the loop (:mod:`hybridlab.monitor.server`) reads the run's shared memory
(:mod:`hybridlab.monitor.feeds`), so the loop does no work for it. The page's stop button
needs the per-run token printed in the terminal (:mod:`hybridlab.monitor.process`) and
takes the Ctrl-C path. ``hybridlab monitor RESULT.h5`` replays a result in the same page.
"""
