"""Implementation of :mod:`coop_estimator.message_filters` (import from there, not from here).

Modules: ``stamps`` (time stamps as integer nanoseconds, the headerless clock), ``filters``
(``SimpleFilter``, ``Subscriber``), ``cache`` (``Cache``), ``synchronizers`` (``TimeSynchronizer``,
``ApproximateTimeSynchronizer``, ``SyncStats``) and ``bench`` (cost per message,
``python -m coop_estimator.sync.bench``).
"""
