"""Time series of scalar diagnostics, appended to diagnostics.h5 by rank 0 and flushed at every
record, so a run that stops early (blow-up, kill) keeps everything recorded until then."""
import h5py
import numpy as np
from h5py import h5s


class DiagnosticsFile:
    def __init__(self, path, names, comm, attrs=None, probes=0, probe_names=("z",)):
        self.rank = comm.getRank()
        self.names = tuple(names)
        self.rows = 0
        self.probe_rows = 0
        self.fh = None
        self.probe_names = tuple(probe_names) if probes else ()
        if self.rank == 0:
            self.fh = h5py.File(path, "w")
            for n in self.names:
                self.fh.create_dataset(n, shape=(0,), maxshape=(None,), dtype="f8",
                                       chunks=(1024,))
            if probes:
                self.fh.create_dataset("probes/time", shape=(0,), maxshape=(None,), dtype="f8",
                                       chunks=(4096,))
                for name in self.probe_names:
                    self.fh.create_dataset(f"probes/{name}", shape=(0, probes),
                                           maxshape=(None, probes), dtype="f8",
                                           chunks=(4096, probes))
            for k, v in (attrs or {}).items():
                self.fh.attrs[k] = v
            # one record = one value per series: written through h5py's low-level calls on
            # dataset ids kept here (the high-level lookup, resize and slicing cost ~8x more,
            # which in runs that record every few steps is a good part of the step)
            self._ids = [self.fh[n].id for n in self.names]
            self._one = h5s.create_simple((1,))
            self._value = np.empty(1)

    def append(self, record):
        if self.fh is None:
            return
        row = self.rows
        for n, dsid in zip(self.names, self._ids):
            dsid.set_extent((row + 1,))
            space = dsid.get_space()
            space.select_hyperslab((row,), (1,))
            self._value[0] = record[n]
            dsid.write(self._one, space, self._value)
        self.rows += 1
        self.fh.flush()

    def append_probes(self, times, rows):
        """times (n,), rows: name → array (n, n_probes)."""
        if self.fh is None or len(times) == 0:
            return
        n = len(times)
        t_ds = self.fh["probes/time"]
        t_ds.resize((self.probe_rows + n,))
        t_ds[self.probe_rows:] = times
        for name in self.probe_names:
            ds = self.fh[f"probes/{name}"]
            ds.resize((self.probe_rows + n, ds.shape[1]))
            ds[self.probe_rows:] = rows[name]
        self.probe_rows += n
        self.fh.flush()

    def set_attrs(self, **attrs):
        if self.fh is not None:
            for k, v in attrs.items():
                self.fh.attrs[k] = v

    def close(self):
        if self.fh is not None:
            self._ids = []
            self.fh.close()
            self.fh = None


def read_diagnostics(path):
    with h5py.File(path, "r") as fh:
        out = {k: np.asarray(fh[k]) for k in fh.keys() if isinstance(fh[k], h5py.Dataset)}
        if "probes" in fh:
            for name in fh["probes"]:
                out[f"probes/{name}"] = np.asarray(fh["probes"][name])
        out["attrs"] = dict(fh.attrs)
    return out
