"""Slim model files: a stable-baselines3 ``model.zip`` with the weights that act, and nothing for training.

A ``model.zip`` as stable-baselines3 saves it holds, beside the weights that choose the
actions, each optimizer's state (Adam's two moments: twice the weights it trains) and the
networks that only training uses: the critics (SAC's and TD3's Q-networks and their target
copies, PPO's value network), TD3's target actor, DQN's target Q-network.
:func:`slim_model` rewrites a ``model.zip`` in place without them, deflated, with an entry
``slim.json`` that says what was dropped; :func:`load` loads such a file.  Every weight
``model.predict`` reads (PPO's actor, the actor of SAC and TD3, DQN's Q-network) is saved
exactly, so a slim model acts as the full one did and ``agents/evaluate.py`` scores it the
same; the dropped networks keep the fresh initialization of the constructor, so a slim
model cannot resume training where the full one stopped.

``agents/benchmark.py`` slims every model it keeps; ``python agents/slim.py --folders DIR ...``
slims the ``model.zip`` files under the folders (those already slim are left as they are)
and prints the sizes before and after.

Examples
--------
::

    python agents/slim.py --folders docs/benchmark
"""

from __future__ import annotations

import io
import json
import os
import sys
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from polyworld._io import atomic_path

#: The entry of a slim model.zip that says what was dropped (stable-baselines3 ignores it).
MARKER = "slim.json"
#: State-dict prefixes of the policy's training-only networks: the critics (SAC's and TD3's Q-networks,
#: PPO's value network, RecurrentPPO's critic LSTM) and the target networks.  The features extractors
#: the actor shares stay (they have no prefix of their own here).
TRAINING_ONLY = ("critic.", "critic_target.", "actor_target.", "q_net_target.", "value_net.", "mlp_extractor.value_net.",
                 "lstm_critic.")
#: The weights entry of stable-baselines3's model.zip.
POLICY_ENTRY = "policy.pth"


def is_slim(path: str | os.PathLike) -> bool:
    """Whether the ``model.zip`` at ``path`` is slim (has a :data:`MARKER` entry)."""
    with zipfile.ZipFile(path) as z:
        return MARKER in z.namelist()


def _optimizer_entry(name: str) -> bool:
    # SB3 names them <attribute>.optimizer.pth, and SAC's entropy optimizer ent_coef_optimizer.pth
    return name.endswith(".pth") and name[: -len(".pth")].endswith("optimizer")


def slim_model(path: str | os.PathLike) -> dict:
    """Rewrite the ``model.zip`` at ``path`` in place without optimizer state and training-only networks.

    Returns ``{"path", "bytes_before", "bytes_after", "dropped_entries", "dropped_keys"}``
    (``dropped_keys``: the policy state-dict keys left out).  A file that is already slim is
    left as it is.  The new file is written beside the old one and then moved over it, so
    an interrupted call leaves the old file whole.
    """
    import torch

    path = Path(path)
    before = path.stat().st_size
    if is_slim(path):
        return {"path": str(path), "bytes_before": before, "bytes_after": before, "dropped_entries": [], "dropped_keys": []}
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        if POLICY_ENTRY not in names or "data" not in names:
            raise ValueError(f"{path} (entries: {names}) is not a stable-baselines3 model.zip: it needs 'data' and "
                             f"{POLICY_ENTRY!r}")
        entries = {n: z.read(n) for n in names}
    dropped_entries = [n for n in names if _optimizer_entry(n)]
    state = torch.load(io.BytesIO(entries[POLICY_ENTRY]), map_location="cpu", weights_only=True)
    dropped_keys = [k for k in state if k.startswith(TRAINING_ONLY)]
    buf = io.BytesIO()
    torch.save({k: v for k, v in state.items() if k not in dropped_keys}, buf)
    entries[POLICY_ENTRY] = buf.getvalue()
    marker = {
        "dropped_entries": dropped_entries,
        "dropped_prefixes": sorted({p for p in TRAINING_ONLY if any(k.startswith(p) for k in dropped_keys)}),
        "note": "slim model (agents/slim.py): the weights that act, no optimizer state, no critics or target "
                "networks; evaluate it with agents/evaluate.py, it cannot resume training",
    }  # fmt: skip
    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=9) as z:
        for n in names:
            if n not in dropped_entries:
                z.writestr(n, entries[n])
        z.writestr(MARKER, json.dumps(marker, indent=2) + "\n")
    return {"path": str(path), "bytes_before": before, "bytes_after": path.stat().st_size,
            "dropped_entries": dropped_entries, "dropped_keys": dropped_keys}  # fmt: skip


def load(cls, path: str | os.PathLike, **kwargs):
    """Load the slim ``model.zip`` at ``path`` as an instance of the stable-baselines3 class ``cls``.

    ``kwargs`` go to ``cls.load`` (``env``, ``device``).  Every weight the file holds must
    be a weight of the model, and every weight it lacks one of a dropped training-only
    network (:data:`TRAINING_ONLY`); otherwise this raises a ``ValueError`` naming the keys.
    """
    with zipfile.ZipFile(path) as z:
        marker = json.loads(z.read(MARKER))
    prefixes = tuple(marker["dropped_prefixes"])

    class Misfit(Exception):  # not a ValueError or RuntimeError: SB3's load catches those to patch old files
        pass

    class Slim(cls):
        def set_parameters(self, load_path_or_dict, exact_match=True, device="auto"):
            want = set(self.policy.state_dict())
            have = set(load_path_or_dict["policy"])
            missing = sorted(k for k in want - have if not k.startswith(prefixes))
            extra = sorted(have - want)
            if missing or extra:
                raise Misfit(f"slim model {str(path)!r} does not fit {cls.__name__}'s policy: missing {missing}, "
                             f"unexpected {extra}")  # fmt: skip
            super().set_parameters(load_path_or_dict, exact_match=False, device=device)

    Slim.__name__ = Slim.__qualname__ = cls.__name__
    try:
        return Slim.load(str(path), **kwargs)
    except Misfit as e:
        raise ValueError(str(e)) from None


@dataclass
class Args:
    """Slim every model.zip under the given folders (optimizer state and training-only networks dropped)."""

    folders: list[str] = field(default_factory=list)
    """folders to search for model.zip files (recursively)"""


def main(argv=None) -> list[dict]:
    import common

    args = common.parse_args(Args, argv)
    if not args.folders:
        raise SystemExit("folders (current value: []) must name at least one folder, e.g. docs/benchmark")
    files = []
    for folder in args.folders:
        if not Path(folder).is_dir():
            raise SystemExit(f"folder (current value: {folder!r}) must be an existing folder")
        files += sorted(Path(folder).rglob(common.MODEL_FILE))
    done = [slim_model(f) for f in files]
    before = sum(d["bytes_before"] for d in done)
    after = sum(d["bytes_after"] for d in done)
    print(f"{len(done)} model files: {before / 1e6:.1f} MB -> {after / 1e6:.1f} MB")
    return done


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    main()
