#include "session.h"

#include <fmt/format.h>

#include <algorithm>

#include "hmr/core/log.h"

namespace hmr::studio {
namespace {

std::string jointName(int joint) {
  return kSmplJointNames[static_cast<std::size_t>(joint)];
}

}  // namespace

Session::Session(std::shared_ptr<Document> document)
    : doc_(std::move(document)), worker_([this] { work(); }) {}

Session::~Session() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
    queue_.clear();
    if (running_) running_->cancel->cancel();
  }
  wake_.notify_all();
  worker_.join();
}

void Session::setFrame(std::size_t frame) {
  if (frame != frame_) selected_ = -1;
  frame_ = frame;
}

void Session::select(int id) {
  selected_ = id;
}

int Session::index(const PersonKey& key) const {
  if (key.frame >= doc_->frameCount() || !doc_->isLoaded(key.frame)) return -1;
  const auto& persons = doc_->frame(key.frame).persons;
  for (std::size_t i = 0; i < persons.size(); ++i) {
    if (persons[i].result.id == key.id) return static_cast<int>(i);
  }
  return -1;
}

const StudioPerson* Session::person(const PersonKey& key) const {
  const int i = index(key);
  return i < 0 ? nullptr : &doc_->frame(key.frame).persons[static_cast<std::size_t>(i)];
}

StudioPerson* Session::mutablePerson(const PersonKey& key) {
  return const_cast<StudioPerson*>(std::as_const(*this).person(key));
}

void Session::notify(const SessionChange& change) {
  if (on_change) on_change(change);
}

void Session::push(Edit edit) {
  history_.resize(done_);  // a new edit drops what could be redone
  if (clean_ && *clean_ > done_) clean_.reset();
  history_.push_back(std::move(edit));
  done_ = history_.size();
  doc_->setModified();
}

// Makes `state` the person's state; `insert` appends it (the person did not exist).
void Session::apply(const PersonKey& key, const std::optional<StudioPerson>& state, bool insert) {
  if (key.frame >= doc_->frameCount() || !doc_->isLoaded(key.frame)) return;
  auto& persons = doc_->frame(key.frame).persons;
  const int i = index(key);
  if (!state) {
    if (i >= 0) persons.erase(persons.begin() + i);
    if (selected_ == key.id && key.frame == frame_) selected_ = -1;
  } else if (insert || i < 0) {
    persons.push_back(*state);
  } else {
    persons[static_cast<std::size_t>(i)] = *state;
  }
  doc_->setModified();
  if (state && state->refit_pending) queueRefit(key, RefitMode::kFinal);
  notify({key});
}

void Session::edit(const PersonKey& key, StudioPerson& p, std::string text, bool refit,
                   const std::function<void(StudioPerson&)>& change) {
  PersonChange c{key, p, std::nullopt};
  change(p);
  if (refit) p.refit_pending = true;
  doc_->touch(p);
  c.after = p;
  push({std::move(text), {std::move(c)}, std::nullopt});
  if (refit) queueRefit(key, RefitMode::kFinal);
  notify({key});
}

int Session::editMany(std::string text, const std::vector<PersonKey>& keys, bool refit,
                      const std::function<void(const PersonKey&, StudioPerson&)>& change) {
  Edit e{std::move(text), {}, frame_};
  for (const PersonKey& key : keys) {
    StudioPerson* p = mutablePerson(key);
    if (p == nullptr) continue;
    PersonChange c{key, *p, std::nullopt};
    change(key, *p);
    if (refit && p->result.reconstructed) p->refit_pending = true;
    doc_->touch(*p);
    c.after = *p;
    e.changes.push_back(std::move(c));
  }
  if (e.changes.empty()) return 0;
  std::vector<std::pair<PersonKey, bool>> changed;  // (person, refit)
  for (const PersonChange& c : e.changes) changed.emplace_back(c.key, c.after->refit_pending);
  push(std::move(e));
  for (const auto& [key, refit_pending] : changed) {
    if (refit_pending) queueRefit(key, RefitMode::kFinal);
    notify({key});
  }
  return static_cast<int>(changed.size());
}

bool Session::moveJoint(const PersonKey& key, int joint, const Eigen::Vector3d& position) {
  StudioPerson* p = mutablePerson(key);
  if (p == nullptr || !p->result.reconstructed || joint < 0 || joint >= kNumJoints ||
      !position.allFinite())
    return false;
  edit(key, *p, fmt::format("Move {} of person {}", jointName(joint), key.id), true,
       [&](StudioPerson& q) {
         q.keypoints.row(joint) = position.transpose();
         q.user_set[static_cast<std::size_t>(joint)] = true;
         q.edited = true;
       });
  return true;
}

bool Session::resetJoint(const PersonKey& key, int joint) {
  StudioPerson* p = mutablePerson(key);
  if (p == nullptr || joint < 0 || joint >= kNumJoints ||
      !p->user_set[static_cast<std::size_t>(joint)])
    return false;
  edit(key, *p, fmt::format("Reset {} of person {}", jointName(joint), key.id), true,
       [&](StudioPerson& q) { q.user_set[static_cast<std::size_t>(joint)] = false; });
  return true;
}

bool Session::resetAllJoints(const PersonKey& key) {
  StudioPerson* p = mutablePerson(key);
  if (p == nullptr || p->userSetCount() == 0) return false;
  edit(key, *p, fmt::format("Reset the joints of person {}", key.id), true,
       [](StudioPerson& q) { q.user_set.fill(false); });
  return true;
}

bool Session::refit(const PersonKey& key) {
  StudioPerson* p = mutablePerson(key);
  if (p == nullptr || !p->result.reconstructed) return false;
  edit(key, *p, fmt::format("Refit person {}", key.id), true,
       [](StudioPerson& q) { q.edited = true; });
  return true;
}

bool Session::deletePerson(const PersonKey& key) {
  StudioPerson* p = mutablePerson(key);
  if (p == nullptr || p->deleted) return false;
  edit(key, *p, fmt::format("Delete person {}", key.id), false, [&](StudioPerson& q) {
    q.deleted = true;
    if (selected_ == key.id && key.frame == frame_) selected_ = -1;
  });
  return true;
}

bool Session::addPerson(std::size_t frame, StudioPerson person) {
  const PersonKey key{frame, person.result.id};
  if (frame >= doc_->frameCount() || !doc_->isLoaded(frame) || index(key) >= 0) return false;
  push({fmt::format("Add person {}", key.id), {{key, std::nullopt, person}}, std::nullopt});
  apply(key, person, true);
  return true;
}

bool Session::beginDrag(const PersonKey& key, int joint) {
  const StudioPerson* p = person(key);
  if (p == nullptr || !p->result.reconstructed || joint < 0 || joint >= kNumJoints) return false;
  if (drag_) endDrag();
  drag_ = Drag{key, joint, *p};
  return true;
}

std::optional<PersonKey> Session::dragKey() const {
  if (!drag_) return std::nullopt;
  return drag_->key;
}

void Session::dragTo(const Eigen::Vector3d& position) {
  if (!drag_ || !position.allFinite()) return;
  StudioPerson* p = mutablePerson(drag_->key);
  if (p == nullptr) {
    drag_.reset();
    return;
  }
  p->keypoints.row(drag_->joint) = position.transpose();
  p->user_set[static_cast<std::size_t>(drag_->joint)] = true;
  p->refit_pending = true;
  queueRefit(drag_->key, RefitMode::kDrag);
  notify({drag_->key});
}

void Session::endDrag() {
  if (!drag_) return;
  const Drag d = std::move(*drag_);
  drag_.reset();
  StudioPerson* p = mutablePerson(d.key);
  if (p == nullptr || !p->refit_pending) return;  // never moved
  p->edited = true;
  doc_->touch(*p);
  push({fmt::format("Move {} of person {}", jointName(d.joint), d.key.id),
        {{d.key, d.before, *p}},
        std::nullopt});
  queueRefit(d.key, RefitMode::kFinal);
  notify({d.key});
}

void Session::cancelDrag() {
  if (!drag_) return;
  const Drag d = std::move(*drag_);
  drag_.reset();
  apply(d.key, d.before, false);
}

std::string Session::undoText() const {
  return canUndo() ? history_[done_ - 1].text : "";
}
std::string Session::redoText() const {
  return canRedo() ? history_[done_].text : "";
}

bool Session::undo() {
  if (drag_) {  // the drag under way is the newest step
    cancelDrag();
    return true;
  }
  if (!canUndo()) return false;
  --done_;
  const Edit& e = history_[done_];
  for (auto c = e.changes.rbegin(); c != e.changes.rend(); ++c)
    apply(c->key, c->before, !c->after.has_value());
  return true;
}

bool Session::redo() {
  if (drag_ || !canRedo()) return false;
  const Edit& e = history_[done_];
  ++done_;
  for (const PersonChange& c : e.changes) apply(c.key, c.after, !c.before.has_value());
  return true;
}

bool Session::modified() const {
  return !clean_ || *clean_ != done_;
}
void Session::markSaved() {
  clean_ = done_;
}
void Session::markRestored() {
  clean_.reset();
}

void Session::reset() {
  {
    std::lock_guard lock(mutex_);
    queue_.clear();
    finished_.clear();
    if (running_) running_->cancel->cancel();
  }
  history_.clear();
  done_ = 0;
  clean_ = 0;
  drag_.reset();
  selected_ = -1;
  frame_ = 0;
}

// ---- refits ----

void Session::queueRefit(const PersonKey& key, RefitMode mode) {
  const StudioPerson* p = person(key);
  if (p == nullptr || !p->result.reconstructed) return;
  {
    std::lock_guard lock(mutex_);
    std::erase_if(queue_, [&](const Job& j) { return j.key == key; });  // superseded
    if (running_ && running_->key == key) running_->cancel->cancel();
    queue_.push_back({key, *p, mode, ++serial_, std::make_shared<CancelToken>()});
  }
  wake_.notify_one();
}

void Session::work() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || !queue_.empty(); });
    if (stop_) return;
    running_ = std::move(queue_.front());
    queue_.pop_front();
    Job job = *running_;
    lock.unlock();
    Done done{job, std::nullopt, {}};
    try {
      PersonResult r = doc_->refit(job.input, job.mode, Control(nullptr, job.cancel.get()));
      if (r.fit.termination != Termination::kCancelled && !job.cancel->cancelled())
        done.result = std::move(r);
    } catch (const std::exception& e) {
      done.error = e.what();
      logger().warn("studio: refit of person {}: {}", job.key.id, e.what());
    }
    lock.lock();
    running_.reset();
    const bool deliver = done.result.has_value() || !done.error.empty();
    if (deliver) finished_.push_back(std::move(done));
    idle_.notify_all();
    if (deliver && on_work) {
      lock.unlock();
      on_work();
      lock.lock();
    }
  }
}

void Session::pump() {
  std::vector<Done> done;
  {
    std::lock_guard lock(mutex_);
    done.swap(finished_);
  }
  for (Done& d : done) {
    if (!d.result) continue;
    StudioPerson* p = mutablePerson(d.job.key);
    if (p == nullptr || !p->sameCorrections(d.job.input)) {
      if (d.job.mode == RefitMode::kDrag && p != nullptr && drag_ && drag_->key == d.job.key) {
        p->result = *d.result;  // a drag shows the latest body it has, a little behind the mouse
        ++applied_;
        notify({d.job.key, true, true, d.result->fit.seconds});
      }
      continue;  // the person changed since: discarded
    }
    if (d.job.mode == RefitMode::kDrag) {
      if (!drag_ || !(drag_->key == d.job.key))
        continue;  // the drag ended: its final refit decides
      p->result = *d.result;
      ++applied_;
      notify({d.job.key, true, true, d.result->fit.seconds});
      continue;
    }
    const StudioPerson input = d.job.input;
    auto settle = [&](StudioPerson& s) {
      if (!s.refit_pending || !s.sameCorrections(input)) return;
      s.result = *d.result;
      s.refit_pending = false;
    };
    settle(*p);
    for (Edit& e : history_) {
      for (PersonChange& c : e.changes) {
        if (!(c.key == d.job.key)) continue;
        if (c.before) settle(*c.before);
        if (c.after) settle(*c.after);
      }
    }
    ++applied_;
    doc_->setModified();
    notify({d.job.key, true, false, d.result->fit.seconds});
  }
}

bool Session::refitsPending() const {
  std::lock_guard lock(mutex_);
  return !queue_.empty() || running_.has_value() || !finished_.empty();
}

void Session::waitIdle() {
  for (;;) {
    {
      std::unique_lock lock(mutex_);
      idle_.wait(lock, [&] { return queue_.empty() && !running_; });
    }
    pump();
    std::lock_guard lock(mutex_);
    if (queue_.empty() && !running_ && finished_.empty()) return;
  }
}

}  // namespace hmr::studio
