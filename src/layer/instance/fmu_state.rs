//! FMU states: a snapshot of the model and the layer's own state, taken, restored, and
//! serialized in the versioned format of `layer::state`.

use super::*;
use crate::layer::state;
use std::any::Any;

/// What a state snapshot holds: the model and the layer's own state.
#[derive(Clone)]
struct Snapshot<M> {
    model: M,
    phase: Phase,
    time: f64,
    /// The interface of the instance it was taken from: a state belongs to it (its model is
    /// integrated by the FMU or by the master).
    interface: Interface,
    /// The time of the last event (model exchange), before which time may not go.
    event_time: f64,
}

impl<M: Model> Instance<M> {
    fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            model: self.model.clone(),
            phase: self.phase,
            time: self.time,
            interface: self.interface,
            event_time: self.event_time,
        }
    }

    fn downcast<'a>(
        &mut self,
        call: Call,
        state: &'a (dyn Any + Send),
    ) -> Result<&'a Snapshot<M>, Status> {
        state.downcast_ref::<Snapshot<M>>().ok_or_else(|| {
            self.report(
                Status::Error,
                call,
                &format!(
                    "the FMU state was not made by a {} instance",
                    M::info().identifier
                ),
            )
        })
    }
}

impl<M: Model> FmuStates for Instance<M> {
    fn get_state(&mut self) -> Result<Box<dyn Any + Send>, Status> {
        self.allow(Call::GetFmuState)?;
        Ok(Box::new(self.snapshot()))
    }

    fn set_state(&mut self, state: &(dyn Any + Send)) -> Status {
        const C: Call = Call::SetFmuState;
        self.answer(|this| {
            this.allow(C)?;
            let s = this.downcast(C, state)?.clone();
            if s.interface != this.interface {
                let (theirs, ours) = (s.interface, this.interface);
                return Err(this.refuse_with(
                    C,
                    format_args!(
                        "the FMU state is of a {theirs:?} instance, this is a {ours:?} one"
                    ),
                ));
            }
            this.model = s.model;
            this.phase = s.phase;
            this.time = s.time;
            this.last_successful_time = s.time;
            this.event_time = s.event_time;
            Ok(())
        })
    }

    fn update_state(&mut self, state: &mut (dyn Any + Send)) -> Status {
        const C: Call = Call::GetFmuState;
        if let Err(s) = self.allow(C) {
            return s;
        }
        let snapshot = self.snapshot();
        match state.downcast_mut::<Snapshot<M>>() {
            Some(s) => {
                *s = snapshot;
                Status::Ok
            }
            None => self.report(
                Status::Error,
                C,
                "the FMU state to update belongs to another model",
            ),
        }
    }

    fn serialize_state(&mut self, state: &(dyn Any + Send)) -> Result<Vec<u8>, Status> {
        self.allow(Call::SerializeFmuState)?;
        let s = self.downcast(Call::SerializeFmuState, state)?;
        let mut w = state::Writer::new(M::info());
        w.put_u8(s.phase.code());
        w.put_u8(s.interface as u8);
        w.put_f64(s.event_time);
        w.put_f64(s.time);
        s.model.write_state(&mut w);
        Ok(w.finish())
    }

    fn deserialize_state(&mut self, bytes: &[u8]) -> Result<Box<dyn Any + Send>, Status> {
        const C: Call = Call::DeserializeFmuState;
        self.allow(C)?;
        let parsed = (|| {
            let mut r = state::Reader::open(M::info(), bytes)?;
            let code = r.get_u8()?;
            let phase = Phase::from_code(code)
                .ok_or_else(|| format!("unknown instance state code {code}"))?;
            let interface = match r.get_u8()? {
                0 => Interface::CoSimulation,
                1 => Interface::ModelExchange,
                other => return Err(format!("unknown interface code {other}")),
            };
            if !crate::layer::calls::phases_of(interface).contains(phase) {
                return Err(format!("a {interface:?} instance has no state {phase:?}"));
            }
            let event_time = r.get_f64()?;
            let time = r.get_f64()?;
            if !time.is_finite() || !(event_time <= time) {
                return Err(format!(
                    "the serialized FMU state holds the time {time} (last event {event_time})"
                ));
            }
            let mut model = M::new();
            model.read_state(&mut r)?;
            r.end()?;
            // Past initialization exactly in the phases after it (an instance in Error may
            // have failed in either).
            let past = !matches!(phase, Phase::Instantiated | Phase::InitializationMode);
            if phase != Phase::Error && model.initialized() != past {
                return Err(format!(
                    "the serialized FMU state holds a {} model in {phase:?}",
                    if past {
                        "not initialized"
                    } else {
                        "initialized"
                    }
                ));
            }
            if !matches!(phase, Phase::Instantiated | Phase::InitializationMode) {
                if let Some(bad) = model.non_finite_output() {
                    return Err(format!("the serialized FMU state gives {bad}"));
                }
            }
            Ok::<_, String>(Snapshot {
                model,
                phase,
                time,
                interface,
                event_time,
            })
        })();
        match parsed {
            Ok(s) => Ok(Box::new(s)),
            Err(why) => Err(self.report(Status::Error, C, &why)),
        }
    }
}
