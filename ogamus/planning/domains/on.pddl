; OGAMUS "on" domain: find objects, go close, pick up, put on / into receptacles, open and close.
;
; Propositional STRIPS with typing and negative preconditions; goals may use exists/not/or. Two steps
; beyond STRIPS, both simulated by ogamus.planning.Domain: a precondition may hold (or <literals>), and
; an effect may delete an atom for every object, (forall (?x - object) (not ...)).
; The vocabulary means what the reference (Lamanna et al., KR 2022) means, so its goals run unchanged:
;   fluents the belief keeps (perceived, or from action effects):  close_to, viewing, on, inside,
;     open, holding, hand_free
;   derived by the problem generator for every object it is given:  discovered
;   not perceived but derived by the belief:  inspected (was close_to and viewing at one step; stays),
;     manipulated (an Open/Close of it succeeded; stays)
;   static affordances from ogamus.core.classes.affordances:  openable, pickupable, receptacle, container
;
; Object classes (tomato, pan, ...) are not listed: the problem generator adds every class the belief
; or the goal uses as a subtype of object (Domain.with_types).
;
; get_close_and_look_at ?o makes close_to ?o and viewing ?o true and viewing FALSE FOR EVERY OTHER
; OBJECT (as in the reference): the agent looks at one thing, so after walking to the pan the planner
; no longer believes it can pick up the tomato it left behind, and orders its moves correctly
; (go to the tomato, pick it up, go to the pan, put it on). close_to of other objects is left alone
; (objects near each other are all within reach); every manipulation also needs viewing, so this
; is enough. Perception reports both as they really are at every step.

; pickup ends every on/inside of the object it lifts (a forall-delete, as it cannot name where the
; object was).
;
; put_on is for receptacles that are not containers (countertop, pan, plate, ...): the result is on.
; put_into is for containers (ogamus.core.classes.CONTAINER: fridge, cabinet, drawer, microwave, box,
; garbagecan), which must be open if they can be closed: the result is inside, as the simulator's
; ground truth and the belief's Put effect have it.

(define (domain on)
  (:requirements :strips :typing :negative-preconditions :existential-preconditions
                 :disjunctive-preconditions :conditional-effects)

  (:predicates
    (discovered ?o - object)      ; the agent knows the object (it is in the problem)
    (inspected ?o - object)       ; the agent has been close to it and looking at it
    (manipulated ?o - object)     ; the agent has opened or closed it in this episode
    (close_to ?o - object)        ; within manipulation reach of the agent
    (viewing ?o - object)         ; in the agent's view
    (hand_free)
    (holding ?o - object)
    (on ?o ?r - object)
    (inside ?o ?c - object)
    (open ?o - object)
    (openable ?o - object)
    (pickupable ?o - object)
    (receptacle ?o - object)
    (container ?o - object))

  (:action get_close_and_look_at
    :parameters (?o - object)
    :precondition (discovered ?o)
    :effect (and (forall (?x - object) (not (viewing ?x))) (close_to ?o) (viewing ?o)))

  (:action inspect
    :parameters (?o - object)
    :precondition (and (discovered ?o) (close_to ?o) (viewing ?o))
    :effect (inspected ?o))

  (:action pickup
    :parameters (?o - object)
    :precondition (and (discovered ?o) (close_to ?o) (viewing ?o) (hand_free) (pickupable ?o))
    :effect (and (holding ?o) (not (hand_free))
                 (forall (?x - object) (and (not (on ?o ?x)) (not (inside ?o ?x))))))

  (:action put_on
    :parameters (?o ?r - object)
    :precondition (and (holding ?o) (not (holding ?r)) (discovered ?r) (close_to ?r) (viewing ?r)
                       (receptacle ?r) (not (container ?r)))
    :effect (and (on ?o ?r) (hand_free) (not (holding ?o))))

  (:action put_into
    :parameters (?o ?c - object)
    :precondition (and (holding ?o) (not (holding ?c)) (discovered ?c) (close_to ?c) (viewing ?c)
                       (container ?c) (or (open ?c) (not (openable ?c))))
    :effect (and (inside ?o ?c) (hand_free) (not (holding ?o))))

  (:action open
    :parameters (?o - object)
    :precondition (and (discovered ?o) (close_to ?o) (viewing ?o) (hand_free) (openable ?o) (not (open ?o)))
    :effect (and (open ?o) (manipulated ?o)))

  (:action close
    :parameters (?o - object)
    :precondition (and (discovered ?o) (close_to ?o) (viewing ?o) (hand_free) (openable ?o) (open ?o))
    :effect (and (not (open ?o)) (manipulated ?o))))
